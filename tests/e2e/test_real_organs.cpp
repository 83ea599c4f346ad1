// Other organs through the whole chain with default settings: the right kidney and the liver
// from the real CT's label map (../shared/data), and the heart-sized phantom from its CT and a
// seed. The hybrid under the global force keeps its volume with no triangle turned inside out,
// and after the grasp's release (and the global force's) it comes back to rest.
#include <gtest/gtest.h>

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
  if (rel.is_number()) EXPECT_LT(rel.get<double>(), 2.0);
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
