// Other organs through the whole chain with default settings: the right kidney and the liver
// from the real CT's label map (../shared/data), and the heart-sized phantom from its CT and a
// seed. The hybrid under the global force keeps its volume with no triangle turned inside out,
// and after the grasp's release (and the global force's) it comes back to rest.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using medspring::test::run_cli;
using medspring::test::TempDir;
namespace fs = std::filesystem;

namespace {

fs::path data(const std::string& name) {
  return medspring::test::shared_data() / "abdomen_ct_3mm" / name;
}

nlohmann::json pipeline(const std::string& input, const TempDir& out) {
  const auto r = run_cli("-q pipeline " + input +
                         " --scenarios global-force,grasp,release --frame-every -1 --no-figures "
                         "--out " +
                         (out.path() / "p").string());
  EXPECT_EQ(r.status, 0) << r.output;
  std::ifstream in(out.path() / "p" / "pipeline.json");
  return nlohmann::json::parse(in);
}

void expect_holds_and_recovers(const nlohmann::json& j) {
  const auto& seg = j["segment"];
  EXPECT_TRUE(seg["simulation_ready"]["met"].get<bool>()) << seg["simulation_ready"].dump();
  EXPECT_LE(seg["edge_length_cv"].get<double>(), 0.25);
  EXPECT_GE(seg["valence6_fraction"].get<double>(), 0.7);
  EXPECT_EQ(j["medial"]["atoms"], 24);
  const auto& gf = j["scenarios"]["global-force"]["hybrid"];
  EXPECT_GE(gf["min_volume_ratio"].get<double>(), 0.9);
  EXPECT_EQ(gf["max_inverted_triangles"].get<int>(), 0);
  // Back within 0.5 mm RMS of rest before the run ends; the grasp's release within 2 s, as
  // the left kidney's (a heart's half kilogram swings back more slowly from the global force).
  for (const char* s : {"global-force", "release"})
    EXPECT_TRUE(j["scenarios"][s]["hybrid"]["return_to_rest_s"].is_number())
        << s << " never came back within 0.5 mm RMS";
  const auto& rel = j["scenarios"]["release"]["hybrid"]["return_to_rest_s"];
  if (rel.is_number()) {
    EXPECT_LT(rel.get<double>(), 2.0);
  }
  EXPECT_EQ(j["scenarios"]["grasp"]["hybrid"]["max_inverted_triangles"].get<int>(), 0);
}

class RealOrgans : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(data("seg_total_v2_fast.nii.gz")))
      GTEST_SKIP() << "shared label map not present at " << data("seg_total_v2_fast.nii.gz");
  }
};

}  // namespace

TEST_F(RealOrgans, RightKidneyFromTheLabelMap) {
  TempDir out("medspring-right-kidney");
  const auto j = pipeline("--label-map " + data("seg_total_v2_fast.nii.gz").string() +
                              " --label 2 --reference " + data("kidney_right_mask.nii.gz").string(),
                          out);
  EXPECT_GE(j["segment"]["dice"].get<double>(), 0.95);
  expect_holds_and_recovers(j);
}

TEST_F(RealOrgans, LiverFromTheLabelMap) {
  TempDir out("medspring-liver");
  const auto j = pipeline("--label-map " + data("seg_total_v2_fast.nii.gz").string() +
                              " --label 5 --reference " + data("liver_mask.nii.gz").string(),
                          out);
  EXPECT_GE(j["segment"]["dice"].get<double>(), 0.95);
  expect_holds_and_recovers(j);
}

TEST(HeartPhantom, ThroughTheChainUnchanged) {
  TempDir out("medspring-heart");
  const auto r = run_cli("-q phantom --organ heart --out " + (out.path() / "heart").string());
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream in(out.path() / "heart" / "phantom.json");
  const nlohmann::json ph = nlohmann::json::parse(in);
  const auto& s = ph["seed_ras_mm"];
  const std::string seed = std::to_string(s[0].get<double>()) + "," +
                           std::to_string(s[1].get<double>()) + "," +
                           std::to_string(s[2].get<double>());
  const auto j =
      pipeline("--image " + (out.path() / "heart" / "ct.nii.gz").string() + " --seed-ras=" + seed +
                   " --reference " + (out.path() / "heart" / "mask.nii.gz").string(),
               out);
  EXPECT_GE(j["segment"]["dice"].get<double>(), 0.95);
  expect_holds_and_recovers(j);
}

namespace {

nlohmann::json medial_json(const std::string& args, const fs::path& out) {
  const auto r = run_cli("-q medial " + args + " --out " + out.string());
  EXPECT_EQ(r.status, 0) << r.output;
  std::ifstream in(out / "medial.json");
  return nlohmann::json::parse(in);
}

double farthest_atom(const nlohmann::json& a, const nlohmann::json& b) {
  double worst = 0;
  for (const auto& x : a) {
    double best = 1e300;
    for (const auto& y : b) {
      double d2 = 0;
      for (int k = 0; k < 3; ++k)
        d2 += std::pow(x["position"][k].get<double>() - y["position"][k].get<double>(), 2);
      best = std::min(best, std::sqrt(d2));
    }
    worst = std::max(worst, best);
  }
  return worst;
}

}  // namespace

// The real organs' masks and their balloons' surfaces alone give the same atoms (within one of
// the CT's 3 mm voxels), branched or not.
TEST_F(RealOrgans, MedialOfABalloonsSurfaceAloneIsThatOfItsMask) {
  for (const char* organ : {"kidney_left", "kidney_right", "liver"}) {
    TempDir out("medspring-real-medial");
    const std::string mask = data(std::string(organ) + "_mask.nii.gz").string();
    const auto r = run_cli("-q segment --mask " + mask + " --out " + (out.path() / "s").string());
    ASSERT_EQ(r.status, 0) << r.output;
    const auto a = medial_json("--mask " + mask, out.path() / "from_mask");
    const auto b = medial_json("--surface " + (out.path() / "s" / "surface.ply").string(),
                               out.path() / "from_surface");
    EXPECT_EQ(a["metrics"]["branches"], b["metrics"]["branches"]) << organ;
    EXPECT_LE(std::abs(static_cast<int>(a["atoms"].size()) - static_cast<int>(b["atoms"].size())),
              1)
        << organ;
    EXPECT_LE(farthest_atom(a["atoms"], b["atoms"]), 3.0) << organ;
    EXPECT_LE(farthest_atom(b["atoms"], a["atoms"]), 3.0) << organ;
  }
}
