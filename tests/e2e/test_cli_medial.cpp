// `medspring medial`: outputs on good masks, clear refusals on bad ones.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "medspring/image/phantom.hpp"
#include "medspring/image/volume_io.hpp"
#include "test_support.hpp"

using namespace medspring;
using medspring::test::run_cli;
using medspring::test::TempDir;
namespace fs = std::filesystem;

namespace {

const KidneyPhantom& phantom() {
  static const KidneyPhantom p = make_kidney_phantom();
  return p;
}

struct Files {
  TempDir dir{"medspring-medial"};
  fs::path mask, two_parts, empty, at_border, ct;
  Files() {
    const KidneyPhantom& p = phantom();
    mask = dir / "mask.nii.gz";
    write_mask(mask, p.truth);
    Mask two = p.truth;
    two.at(2, 2, 2) = 1;  // a stray voxel far from the kidney
    two_parts = dir / "two.nii.gz";
    write_mask(two_parts, two);
    empty = dir / "empty.nii.gz";
    write_mask(empty, Mask(p.truth.geometry, 0));
    // The kidney shifted so it runs off the image's edge.
    Mask cut(p.truth.geometry, 0);
    const auto& n = p.truth.geometry.size;
    for (int k = 0; k < n[2]; ++k)
      for (int j = 0; j < n[1]; ++j)
        for (int i = 0; i < n[0]; ++i)
          if (p.truth.at(i, j, k) && k + 20 < n[2]) cut.at(i, j, k + 20) = 1;
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i)
        if (p.truth.at(i, j, n[2] / 2)) cut.at(i, j, n[2] - 1) = 1;
    at_border = dir / "border.nii.gz";
    write_mask(at_border, cut);
    ct = dir / "ct.nii.gz";
    write_volume(ct, p.ct);
  }
};

const Files& files() {
  static const Files f;
  return f;
}

nlohmann::json run_ok(const std::string& args, std::string* log = nullptr) {
  TempDir out("medspring-medial-out");
  const auto r = run_cli("-q medial " + args + " --out " + (out.path() / "m").string());
  EXPECT_EQ(r.status, 0) << r.output;
  if (log) *log = r.output;
  for (const char* f : {"medial.json", "skeleton.vtp", "spokes.vtp"})
    EXPECT_TRUE(fs::exists(out.path() / "m" / f)) << f;
  std::ifstream in(out.path() / "m" / "medial.json");
  return nlohmann::json::parse(in);
}

void expect_refused(const std::string& args, const std::string& fragment) {
  TempDir out("medspring-medial-bad");
  const auto r = run_cli("-q medial " + args + " --out " + (out.path() / "m").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("error: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(fragment), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out.path() / "m"));
}

}  // namespace

TEST(CliMedial, PhantomKidneyGivesAtomsSpokesAndViews) {
  const auto j =
      run_ok("--mask " + files().mask.string() + " --atoms 24 --spokes 18 --theta 90 --cap-spokes");
  EXPECT_EQ(j["format"], "medspring-medial");
  EXPECT_EQ(j["atoms"].size(), 24u);
  EXPECT_GT(j["metrics"]["min_clearance_mm"].get<double>(), 0.0);
  EXPECT_LT(j["metrics"]["max_spoke_gap_mm"].get<double>(), 1.5);
  EXPECT_GE(j["metrics"]["coverage_with_cap_spokes"].get<double>(),
            j["metrics"]["coverage"].get<double>());
  EXPECT_GT(j["metrics"]["cap_spokes"].get<int>(), 0);
}

TEST(CliMedial, SeveralPartsKeepTheLargestAndSaySo) {
  std::string log;
  const auto j = run_ok("--mask " + files().two_parts.string(), &log);
  EXPECT_NE(log.find("separate parts"), std::string::npos) << log;
  EXPECT_EQ(j["atoms"].size(), 24u);
}

TEST(CliMedial, OrganCutOffByTheImageEdgeIsWarnedAbout) {
  std::string log;
  run_ok("--mask " + files().at_border.string(), &log);
  EXPECT_NE(log.find("edge of the image"), std::string::npos) << log;
}

TEST(CliMedial, BadInputsAreRefused) {
  expect_refused("--mask " + files().empty.string(), "empty");
  expect_refused("--mask " + files().ct.string(), "not binary");
  expect_refused("--mask " + files().mask.string() + " --atoms 1", "--atoms 1");
  expect_refused("--mask " + files().mask.string() + " --spokes 2", "--spokes 2");
  expect_refused("--mask " + files().mask.string() + " --theta 180", "--theta");
  expect_refused("--mask " + files().mask.string() + " --theta 0", "--theta");
  expect_refused("--mask /no/such/mask.nii.gz", "no such file");
}
