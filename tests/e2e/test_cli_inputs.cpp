// The inputs users already have give the models the stages give one by one: a label map
// through `pipeline` as through segment, medial and build; a balloon's surface alone through
// `medial` as the mask it came from.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>

#include "medspring/mesh/aabb_tree.hpp"
#include "medspring/mesh/io/mesh_io.hpp"
#include "test_support.hpp"

using namespace medspring;
using medspring::test::run_cli;
using medspring::test::TempDir;
namespace fs = std::filesystem;

namespace {

nlohmann::json read_json(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

void run_ok(const std::string& args) {
  const auto r = run_cli("-q " + args);
  ASSERT_EQ(r.status, 0) << args << "\n" << r.output;
}

struct Phantom {
  TempDir dir{"medspring-inputs"};
  fs::path mask;
  Phantom() {
    run_ok("phantom --out " + (dir / "p").string());
    mask = dir / "p" / "mask.nii.gz";
  }
};

const Phantom& phantom() {
  static const Phantom p;
  return p;
}

// The 95th percentile of the distances from each surface's vertices to the other surface.
double hausdorff95(const TriMesh& a, const TriMesh& b) {
  std::vector<double> d;
  for (const auto& [from, to] : {std::pair{&a, &b}, std::pair{&b, &a}}) {
    const AabbTree tree(*to);
    for (const Vec3& v : from->vertices) d.push_back(tree.closest_point(v).distance);
  }
  std::sort(d.begin(), d.end());
  return d[static_cast<size_t>(0.95 * (d.size() - 1))];
}

Vec3 position(const nlohmann::json& atom) {
  const auto& p = atom["position"];
  return Vec3(p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
}

// The farthest any atom of `a` lies from its nearest atom of `b`.
double farthest_atom(const nlohmann::json& a, const nlohmann::json& b) {
  double worst = 0;
  for (const auto& x : a) {
    double best = 1e300;
    for (const auto& y : b) best = std::min(best, (position(x) - position(y)).norm());
    worst = std::max(worst, best);
  }
  return worst;
}

}  // namespace

TEST(CliInputs, PipelineFromALabelMapGivesTheModelOfSegmentMedialAndBuild) {
  TempDir d("medspring-inputs-out");
  const std::string map = phantom().mask.string();
  run_ok("pipeline --label-map " + map +
         " --label 1 --no-tune --no-figures --scenarios global-force --frame-every -1 --out " +
         (d / "p").string());
  run_ok("segment --label-map " + map + " --label 1 --vertices 458 --out " + (d / "s").string());
  run_ok("medial --mask " + (d / "s" / "mask.nii.gz").string() + " --surface " +
         (d / "s" / "surface.ply").string() + " --out " + (d / "m").string());
  run_ok("build --surface " + (d / "s" / "surface.ply").string() + " --medial " +
         (d / "m" / "medial.json").string() + " --out " + (d / "hybrid.json").string());
  const nlohmann::json piped = read_json(d / "p" / "untuned" / "hybrid.json");
  const nlohmann::json staged = read_json(d / "hybrid.json");
  for (const char* key : {"points", "surface_faces", "families", "volume"})
    EXPECT_EQ(piped[key], staged[key]) << key;
  EXPECT_EQ(piped["report"], staged["report"]);
  // The pipeline's segmentation is the label map's, as segment makes it.
  EXPECT_EQ(read_json(d / "p" / "segment" / "segment.json")["input"]["label_map"], map);
}

TEST(CliInputs, AMaskIsTheLabelMapOfOneLabel) {
  TempDir d("medspring-inputs-out");
  run_ok("segment --mask " + phantom().mask.string() + " --vertices 458 --out " +
         (d / "m").string());
  run_ok("segment --label-map " + phantom().mask.string() + " --label 1 --vertices 458 --out " +
         (d / "l").string());
  const TriMesh a = read_mesh(d / "m" / "surface.ply"), b = read_mesh(d / "l" / "surface.ply");
  EXPECT_EQ(a.vertices, b.vertices);
  EXPECT_EQ(a.faces, b.faces);
}

// A balloon's surface alone gives the atoms of the mask it came from: `medial --mask` fits
// the balloon `segment` fits to the mask and takes the medial representation of its surface,
// as `medial --surface` does of the file.
TEST(CliInputs, MedialFromABalloonsSurfaceAloneGivesTheAtomsOfItsMask) {
  TempDir d("medspring-inputs-out");
  const std::string mask = phantom().mask.string();
  run_ok("segment --mask " + mask + " --out " + (d / "s").string());
  run_ok("medial --mask " + mask + " --out " + (d / "from_mask").string());
  run_ok("medial --surface " + (d / "s" / "surface.ply").string() + " --out " +
         (d / "from_surface").string());
  // One voxel: the largest side of the image's (1.5 x 1.5 x 2.5 mm).
  const double voxel = 2.5;
  const nlohmann::json a = read_json(d / "from_mask" / "medial.json");
  const nlohmann::json b = read_json(d / "from_surface" / "medial.json");
  EXPECT_EQ(a["metrics"]["surface"], "balloon fitted to the mask");
  EXPECT_EQ(a["metrics"]["voxel_mm"], b["metrics"]["voxel_mm"]);
  // The surface each cast its spokes to: every spoke ends on it.
  for (const auto* m : {&a, &b}) EXPECT_LE((*m)["metrics"]["max_spoke_gap_mm"].get<double>(), 1e-6);
  EXPECT_LE(std::abs(static_cast<int>(a["atoms"].size()) - static_cast<int>(b["atoms"].size())), 1);
  EXPECT_LE(farthest_atom(a["atoms"], b["atoms"]), voxel);
  EXPECT_LE(farthest_atom(b["atoms"], a["atoms"]), voxel);
}

// The balloon `medial --mask` fits and the one `segment` writes are one surface, within a voxel
// (HD95) also when segment resamples it to the paper's resolution.
TEST(CliInputs, TheBalloonOfAMaskIsItsSegmentation) {
  TempDir d("medspring-inputs-out");
  const std::string mask = phantom().mask.string();
  run_ok("segment --mask " + mask + " --out " + (d / "fine").string());
  run_ok("segment --mask " + mask + " --vertices 458 --out " + (d / "coarse").string());
  EXPECT_LE(
      hausdorff95(read_mesh(d / "fine" / "surface.ply"), read_mesh(d / "coarse" / "surface.ply")),
      2.5);
}

TEST(CliInputs, PipelineWithPaperBuildsAndTunesThePapersOwnModels) {
  TempDir dir("medspring-pipeline-paper");
  run_ok("phantom --voxel-mm 3 --out " + (dir / "p").string());
  run_ok("pipeline --image " + (dir / "p" / "ct.nii.gz").string() +
         " --seed-ras=0,0,0 --paper --no-figures --scenarios grasp --frame-every -1 --out " +
         (dir / "out").string());
  const nlohmann::json summary = read_json(dir / "out" / "pipeline.json");
  EXPECT_EQ(summary["models"], "the paper's (--paper)");
  EXPECT_EQ(summary["tune"]["chosen"]["scaling"], "paper");
  for (const char* file : {"hybrid.json", "surface_only.json"}) {
    const nlohmann::json model = read_json(dir / "out" / file);
    EXPECT_EQ(model["damper_mode"], "along-spring-everywhere") << file;
    EXPECT_FALSE(model.contains("volume")) << file;
  }
  const nlohmann::json hybrid = read_json(dir / "out" / "hybrid.json");
  const auto& report = hybrid["report"];
  EXPECT_FALSE(hybrid.contains("clusters"));  // ties that keep only their lengths
  EXPECT_EQ(report["fill_in_ties"], 0);
  EXPECT_EQ(report["springs"]["return"], report["surface_points"]);  // none on the atoms
  EXPECT_GT(report["atoms"].get<int>(), 0);
}
