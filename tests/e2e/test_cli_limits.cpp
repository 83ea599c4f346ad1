// Limits that stop a typo from doing harm: each names the option and its bound, exits with
// status 2 and writes nothing.
#include <gtest/gtest.h>

#include <fstream>

#include "e2e/cli_refusal.hpp"
#include "test_support.hpp"

using medspring::test::expect_cli_refusal;
using medspring::test::run_cli;
using medspring::test::TempDir;
namespace fs = std::filesystem;

namespace {

struct Phantom {
  TempDir dir{"medspring-limits"};
  fs::path ct, mask;
  std::string seed;
  Phantom() {
    const auto r = run_cli("-q phantom --out " + (dir / "p").string());
    EXPECT_EQ(r.status, 0) << r.output;
    ct = dir / "p" / "ct.nii.gz";
    mask = dir / "p" / "mask.nii.gz";
    std::ifstream in(dir / "p" / "phantom.json");
    const std::string text((std::istreambuf_iterator<char>(in)), {});
    const auto at = text.find("\"seed_ras_mm\"");
    for (char c : text.substr(text.find('[', at) + 1, text.find(']', at) - text.find('[', at) - 1))
      if (!std::isspace(static_cast<unsigned char>(c))) seed += c;
  }
};

const Phantom& phantom() {
  static const Phantom p;
  return p;
}

fs::path out_path(const TempDir& d) {
  return d.path() / "out";
}

}  // namespace

TEST(CliLimits, MoreAtomsThanTheSkeletonHolds) {
  TempDir d("medspring-limit");
  expect_cli_refusal(
      "medial --mask " + phantom().mask.string() + " --atoms 100000 --out " + out_path(d).string(),
      out_path(d), {"--atoms 100000", "more than the skeleton holds", "expected"});
}

TEST(CliLimits, SpokesOutOfRange) {
  TempDir d("medspring-limit");
  for (const char* bad : {"--spokes 1000", "--spokes 2", "--prune-ratio -1", "--cover-scale 0"})
    expect_cli_refusal(
        "medial --mask " + phantom().mask.string() + " " + bad + " --out " + out_path(d).string(),
        out_path(d), {bad, "expected"});
}

TEST(CliLimits, VertexCountsBeyondWhatTheImageSupports) {
  TempDir d("medspring-limit");
  expect_cli_refusal("segment --label-map " + phantom().mask.string() +
                         " --label 1 --vertices 5000000 --out " + out_path(d).string(),
                     out_path(d),
                     {"--vertices 5000000", "finer than the image supports", "expected at most"});
  expect_cli_refusal("segment --label-map " + phantom().mask.string() +
                         " --label 1 --edge-mm 0.01 --out " + out_path(d).string(),
                     out_path(d), {"--edge-mm", "finer than the image supports"});
  expect_cli_refusal("pipeline --mask " + phantom().mask.string() +
                         " --vertices 5000000 --no-tune --out " + out_path(d).string(),
                     out_path(d), {"--vertices 5000000", "expected at most"});
}

TEST(CliLimits, IterationsAndSnapshotsOutOfRange) {
  TempDir d("medspring-limit");
  const std::string in = "segment --label-map " + phantom().mask.string() + " --label 1 ";
  expect_cli_refusal(in + "--max-iterations 10000000 --out " + out_path(d).string(), out_path(d),
                     {"--max-iterations 10000000", "expected 1 to 20000"});
  std::string many = "0";
  for (int i = 1; i <= 60; ++i) many += "," + std::to_string(i);
  expect_cli_refusal(in + "--snapshots " + many + " --out " + out_path(d).string(), out_path(d),
                     {"--snapshots", "at most 50"});
}

TEST(CliLimits, TiesOutOfRangeAreRefusedBeforeAnythingRuns) {
  TempDir d("medspring-limit");
  for (const char* bad : {"--ties-per-point 1000", "--ties-per-point -1"})
    expect_cli_refusal(
        "pipeline --mask " + phantom().mask.string() + " " + bad + " --out " + out_path(d).string(),
        out_path(d), {bad, "expected 0 to 24"});
}

TEST(CliLimits, TiesBeyondTheAtomsAreRefusedByBuild) {
  TempDir d("medspring-limit");
  const auto r = run_cli("-q segment --mask " + phantom().mask.string() + " --vertices 458 --out " +
                         (d / "s").string());
  ASSERT_EQ(r.status, 0) << r.output;
  expect_cli_refusal("build --surface " + (d / "s" / "surface.ply").string() +
                         " --ties-per-point 1000 --out " + (d / "h.json").string(),
                     d / "h.json", {"--ties-per-point", "1000"});
}

TEST(CliLimits, FrameCountsOutOfRange) {
  TempDir d("medspring-limit");
  expect_cli_refusal("pipeline --mask " + phantom().mask.string() + " --frame-every -5 --out " +
                         out_path(d).string(),
                     out_path(d), {"--frame-every -5", "expected"});
  // One frame a step: thousands of frames per run, found once the scenario is known.
  expect_cli_refusal("pipeline --mask " + phantom().mask.string() +
                         " --no-tune --no-figures --scenarios global-force --frame-every 1 --out " +
                         out_path(d).string(),
                     out_path(d), {"--frame-every 1", "frames per model", "at most 1000"});
}

TEST(CliLimits, AnUnknownScenarioIsRefusedBeforeAnythingRuns) {
  TempDir d("medspring-limit");
  expect_cli_refusal("pipeline --mask " + phantom().mask.string() +
                         " --scenarios global-force,glboal-force --out " + out_path(d).string(),
                     out_path(d), {"--scenarios glboal-force", "neither a preset"});
}

TEST(CliLimits, InputsGivenTwiceOrNotAtAll) {
  TempDir d("medspring-limit");
  expect_cli_refusal("pipeline --image " + phantom().ct.string() + " --seed-ras=" + phantom().seed +
                         " --mask " + phantom().mask.string() + " --out " + out_path(d).string(),
                     out_path(d), {"--image / --label-map / --mask", "exactly one"});
  expect_cli_refusal(
      "pipeline --label-map " + phantom().mask.string() + " --out " + out_path(d).string(),
      out_path(d), {"--label-map", "--label N"});
  expect_cli_refusal("medial --out " + out_path(d).string(), out_path(d),
                     {"--mask / --surface", "missing"});
}
