// End-to-end balloon segmentation on the real abdominal CT in ../shared/data (never committed).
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

nlohmann::json segment(const std::string& args) {
  TempDir out("medspring-real");
  const auto r = run_cli("-q segment " + args + " --out " + (out.path() / "s").string());
  EXPECT_EQ(r.status, 0) << r.output;
  std::ifstream in(out.path() / "s" / "segment.json");
  return nlohmann::json::parse(in);
}

void expect_simulation_ready(const nlohmann::json& j) {
  EXPECT_TRUE(j["closed"].get<bool>());
  EXPECT_TRUE(j["manifold"].get<bool>());
  EXPECT_TRUE(j["outward"].get<bool>());
  EXPECT_EQ(j["genus"].get<int>(), 0);
  EXPECT_EQ(j["self_intersections"].get<int>(), 0);
  EXPECT_LE(j["edge_length_cv"].get<double>(), 0.25);
  EXPECT_GE(j["valence6_fraction"].get<double>(), 0.7);
}

class RealCt : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(data("ct.nii.gz")))
      GTEST_SKIP() << "shared CT not present at " << data("ct.nii.gz");
  }
};

}  // namespace

// Seeds are the reference masks' centroids (PROVENANCE.md), which lie in the renal sinus.
TEST_F(RealCt, LeftKidneyFromTheSeedAlone) {
  const auto j = segment("--image " + data("ct.nii.gz").string() +
                         " --seed-ras -78.1,125.6,357.4 --reference " +
                         data("kidney_left_mask.nii.gz").string());
  EXPECT_GE(j["dice"].get<double>(), 0.90);
  EXPECT_LE(j["mean_surface_distance_mm"].get<double>(), 2.0);
  expect_simulation_ready(j);
}

TEST_F(RealCt, RightKidneyWithTheSameSettings) {
  const auto j = segment("--image " + data("ct.nii.gz").string() +
                         " --seed-voxel 82.52,40.26,83.79 --reference " +
                         data("kidney_right_mask.nii.gz").string());
  // The thresholds (Dice >= 0.85); the right kidney's dilated pelvis and its contact
  // with the duodenum make it the harder case (measured 0.88 to 0.92 over seeds 3 mm apart).
  EXPECT_GE(j["dice"].get<double>(), 0.85);
  EXPECT_LE(j["mean_surface_distance_mm"].get<double>(), 2.5);
  expect_simulation_ready(j);
}

TEST_F(RealCt, LeftKidneyIsStableUnderSeedPlacement) {
  // Seeds 3 mm off the centroid along each axis: the result must not hinge on the exact click.
  for (const char* seed : {"-75.1,125.6,357.4", "-81.1,125.6,357.4", "-78.1,128.6,357.4",
                           "-78.1,122.6,357.4", "-78.1,125.6,360.4", "-78.1,125.6,354.4"}) {
    const auto j = segment("--image " + data("ct.nii.gz").string() + " --seed-ras " + seed +
                           " --reference " + data("kidney_left_mask.nii.gz").string());
    EXPECT_GE(j["dice"].get<double>(), 0.90) << seed;
  }
}

TEST_F(RealCt, LeftKidneyAtThePapersResolution) {
  const auto j = segment("--image " + data("ct.nii.gz").string() +
                         " --seed-ras -78.1,125.6,357.4 --vertices 458 --reference " +
                         data("kidney_left_mask.nii.gz").string());
  EXPECT_NEAR(j["vertices"].get<int>(), 458, 60);
  EXPECT_GE(j["dice"].get<double>(), 0.88);
  expect_simulation_ready(j);
}

TEST_F(RealCt, FitsTheTotalSegmentatorLabel) {
  const auto j = segment("--label-map " + data("seg_total_v2_fast.nii.gz").string() +
                         " --label 3 --reference " + data("seg_total_v2_fast.nii.gz").string() +
                         " --reference-label 3");
  EXPECT_GE(j["dice"].get<double>(), 0.95);
  expect_simulation_ready(j);
}

TEST_F(RealCt, FitsTheLiverCutOffByTheImageEdge) {
  const auto j = segment("--label-map " + data("seg_total_v2_fast.nii.gz").string() +
                         " --label 5 --reference " + data("liver_mask.nii.gz").string());
  EXPECT_GE(j["dice"].get<double>(), 0.95);
  expect_simulation_ready(j);
}

namespace {

nlohmann::json medial(const std::string& args) {
  TempDir out("medspring-real-medial");
  const auto r = run_cli("-q medial " + args + " --out " + (out.path() / "m").string());
  EXPECT_EQ(r.status, 0) << r.output;
  std::ifstream in(out.path() / "m" / "medial.json");
  return nlohmann::json::parse(in);
}

}  // namespace

// The paper's settings, and no change of them between organs.
TEST_F(RealCt, MedialOfKidneysAndLiver) {
  for (const char* organ :
       {"kidney_left_mask.nii.gz", "kidney_right_mask.nii.gz", "liver_mask.nii.gz"}) {
    const auto j = medial("--mask " + data(organ).string() + " --atoms 24 --spokes 18 --theta 90");
    EXPECT_EQ(j["atoms"].size(), 24u) << organ;
    for (const auto& a : j["atoms"]) EXPECT_EQ(a["spokes"].size(), 18u);
    EXPECT_GT(j["metrics"]["min_clearance_mm"].get<double>(), 0.0) << organ;
    EXPECT_LE(j["metrics"]["max_spoke_gap_mm"].get<double>(), 1.5) << organ;
    EXPECT_EQ(j["metrics"]["missed_spokes"].get<int>(), 0) << organ;
    EXPECT_GT(j["metrics"]["coverage"].get<double>(), 0.0) << organ;
  }
}

// The paper's claim on the real left kidney: under the global force the hybrid keeps its
// volume while the surface alone caves in; after the grasp's release both come back to rest.
TEST_F(RealCt, HybridKeepsTheLeftKidneysShapeWhereTheSurfaceAloneCavesIn) {
  TempDir out("medspring-real-pipeline");
  const auto r =
      run_cli("-q pipeline --image " + data("ct.nii.gz").string() +
              " --seed-ras=-78.1,125.6,357.4 --scenarios global-force,release --frame-every -1 "
              "--reference " +
              data("kidney_left_mask.nii.gz").string() + " --out " + (out.path() / "p").string());
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream in(out.path() / "p" / "pipeline.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_GT(j["segment"]["dice"].get<double>(), 0.9);
  EXPECT_DOUBLE_EQ(j["hybrid"]["tied_fraction"].get<double>(), 1.0);
  const auto& gh = j["scenarios"]["global-force"]["hybrid"];
  const auto& gs = j["scenarios"]["global-force"]["surface_only"];
  EXPECT_GT(gh["min_volume_ratio"].get<double>(), 0.9);
  EXPECT_LT(gs["min_volume_ratio"].get<double>(), gh["min_volume_ratio"].get<double>() - 0.15);
  EXPECT_EQ(gh["max_inverted_triangles"].get<int>(),
            0);  // oriented spokes: the cap cannot turn inside out
  EXPECT_GT(gs["max_inverted_triangles"].get<int>(), 10);
  EXPECT_GT(gs["max_self_intersections"].get<int>(), 2 * gh["max_self_intersections"].get<int>());
  for (const char* model : {"hybrid", "surface_only"}) {
    const auto& rel = j["scenarios"]["release"][model];
    ASSERT_TRUE(rel["return_to_rest_s"].is_number())
        << model << " never came back within 0.5 mm RMS";
    EXPECT_LT(rel["return_to_rest_s"].get<double>(), 2.0) << model;
    ASSERT_TRUE(gh["return_to_rest_s"].is_number());
    EXPECT_LT(gh["return_to_rest_s"].get<double>(), 2.0);
  }
  EXPECT_TRUE(fs::exists(out.path() / "p" / "report.md"));
  // The hybrid was tuned to the default target, and the calibrator got there.
  EXPECT_TRUE(j["tune"]["calibrator"]["converged"].get<bool>());
  EXPECT_TRUE(fs::exists(out.path() / "p" / "tune" / "tune.png"));
}
