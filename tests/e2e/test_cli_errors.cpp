// Every user-facing failure of `medspring segment` gives one clear error line naming the
// input and what was expected, a non-zero exit, and no partial outputs.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

#include "test_support.hpp"

using medspring::test::run_cli;
using medspring::test::slurp;
using medspring::test::TempDir;
namespace fs = std::filesystem;

namespace {

// The phantom, written once for all tests in this file.
const fs::path& phantom_dir() {
  static TempDir dir("medspring-cli-phantom");
  static bool made = [] {
    const auto r = run_cli("-q phantom --out " + (dir.path() / "p").string());
    EXPECT_EQ(r.status, 0) << r.output;
    return true;
  }();
  (void)made;
  static const fs::path p = dir.path() / "p";
  return p;
}

std::string seed_ras() {
  // The phantom's kidney centre, from phantom.json: [x, y, z].
  std::ifstream in(phantom_dir() / "phantom.json");
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  const auto at = text.find("\"kidney_center_ras_mm\"");
  const auto open = text.find('[', at), close = text.find(']', at);
  std::string v = text.substr(open + 1, close - open - 1);
  std::string out;
  for (char c : v)
    if (!std::isspace(static_cast<unsigned char>(c))) out += c;
  return out;
}

// Runs segment expecting failure: exit status 2, an "error:" line containing each fragment,
// and nothing left in the output folder.
void expect_refused(const std::string& args, const std::vector<std::string>& fragments) {
  TempDir out("medspring-cli-out");
  const fs::path target = out.path() / "result";
  const auto r = run_cli("-q segment " + args + " --out " + target.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("error: "), std::string::npos) << r.output;
  for (const auto& f : fragments)
    EXPECT_NE(r.output.find(f), std::string::npos) << "missing '" << f << "' in: " << r.output;
  // One line: the error, and nothing that looks like a crash.
  EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(target)) << "partial outputs left in " << target;
}

}  // namespace

TEST(CliErrors, MissingImageFile) {
  expect_refused("--image /no/such/ct.nii.gz --seed-ras 0,0,0",
                 {"/no/such/ct.nii.gz", "no such file"});
}

TEST(CliErrors, FileThatIsNotAnImage) {
  TempDir d;
  std::ofstream(d / "notes.txt") << "hello\n";
  expect_refused("--image " + (d / "notes.txt").string() + " --seed-ras 0,0,0",
                 {"notes.txt", "not an image"});
}

TEST(CliErrors, TruncatedNiftiGz) {
  TempDir d;
  std::ifstream in(phantom_dir() / "ct.nii.gz", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  std::ofstream(d / "cut.nii.gz", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  expect_refused("--image " + (d / "cut.nii.gz").string() + " --seed-ras " + seed_ras(),
                 {"cut.nii.gz", "truncated"});
}

TEST(CliErrors, TwoDimensionalImage) {
  // Write a one-slice NIfTI by hand: a 348-byte header and 16 x 16 int16 voxels.
  TempDir d;
  std::string h(352, '\0');
  auto put16 = [&](size_t off, std::int16_t v) { std::memcpy(&h[off], &v, 2); };
  auto put32 = [&](size_t off, std::int32_t v) { std::memcpy(&h[off], &v, 4); };
  auto putf = [&](size_t off, float v) { std::memcpy(&h[off], &v, 4); };
  put32(0, 348);
  put16(40, 2);  // two dimensions
  put16(42, 16);
  put16(44, 16);
  put16(46, 1);
  put16(70, 4);   // int16
  put16(72, 16);  // bitpix
  putf(76, 1);
  putf(80, 1);
  putf(84, 1);
  putf(88, 1);
  putf(108, 352);
  putf(112, 1);  // scl_slope
  std::memcpy(&h[344], "n+1", 4);
  std::ofstream f(d / "slice.nii", std::ios::binary);
  f << h << std::string(16 * 16 * 2, '\0');
  f.close();
  expect_refused("--image " + (d / "slice.nii").string() + " --seed-voxel 8,8,0",
                 {"slice.nii", "2-D", "3-D volume"});
}

TEST(CliErrors, SeedOutsideTheVolume) {
  expect_refused("--image " + (phantom_dir() / "ct.nii.gz").string() + " --seed-ras 900,900,900",
                 {"--seed-ras 900,900,900", "outside the volume"});
}

TEST(CliErrors, SeedInAir) {
  expect_refused("--image " + (phantom_dir() / "ct.nii.gz").string() + " --seed-voxel 1,1,36",
                 {"--seed-voxel 1,1,36", "air"});
}

TEST(CliErrors, MalformedSeed) {
  expect_refused("--image " + (phantom_dir() / "ct.nii.gz").string() + " --seed-ras 1,2",
                 {"--seed-ras 1,2", "three numbers"});
}

TEST(CliErrors, LabelAbsentFromTheMap) {
  expect_refused("--label-map " + (phantom_dir() / "mask.nii.gz").string() + " --label 9",
                 {"--label 9", "absent", "labels 1"});
}

TEST(CliErrors, ReferenceOnAnotherGrid) {
  TempDir d;
  const auto other = run_cli("-q phantom --out " + (d / "other").string());
  ASSERT_EQ(other.status, 0);
  // Same phantom, same grid: accepted. A DICOM-free way to get another grid: the shared CT.
  const fs::path ct = medspring::test::shared_data() / "abdomen_ct_3mm" / "ct.nii.gz";
  if (!fs::exists(ct)) GTEST_SKIP() << "shared data not present";
  expect_refused("--image " + (phantom_dir() / "ct.nii.gz").string() + " --seed-ras " + seed_ras() +
                     " --reference " + ct.string(),
                 {"ct.nii.gz", "different grid"});
}

TEST(CliErrors, SucceedsAndWritesEverythingOnGoodInput) {
  TempDir out;
  const fs::path target = out.path() / "seg";
  const auto r =
      run_cli("-q segment --image " + (phantom_dir() / "ct.nii.gz").string() + " --seed-ras " +
              seed_ras() + " --reference " + (phantom_dir() / "mask.nii.gz").string() +
              " --snapshots 0,50 --format vtp --out " + target.string());
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* f : {"surface.vtp", "mask.nii.gz", "segment.json", "preview.png",
                        "snapshots/surface_iter_0000.vtp", "snapshots/surface_iter_0050.vtp"})
    EXPECT_TRUE(fs::exists(target / f)) << f;
  // No temporaries left behind.
  for (const auto& e : fs::recursive_directory_iterator(target))
    EXPECT_EQ(e.path().filename().string().find(".partial-"), std::string::npos) << e.path();
  std::ifstream in(target / "segment.json");
  const std::string json((std::istreambuf_iterator<char>(in)), {});
  for (const char* key : {"\"iterations\"", "\"vertices\"", "\"faces\"", "\"volume_ml\"",
                          "\"edge_length_cv\"", "\"valence6_fraction\"", "\"closed\": true",
                          "\"manifold\": true", "\"self_intersections\": 0", "\"seconds\"",
                          "\"dice\"", "\"mean_surface_distance_mm\"", "\"hausdorff95_mm\""})
    EXPECT_NE(json.find(key), std::string::npos) << key;
}

TEST(CliErrors, HelpListsTheSubcommands) {
  const auto r = run_cli("--help");
  EXPECT_EQ(r.status, 0);
  for (const char* c : {"segment", "phantom", "info", "demo", "medial", "build", "simulate",
                        "pipeline", "tune", "render", "view", "bench"})
    EXPECT_NE(r.output.find(c), std::string::npos) << c;
}

TEST(CliErrors, PipelineRefusesABadTuningTargetOrTiesBeforeDoingAnything) {
  TempDir out("medspring-cli-out");
  for (const char* bad : {"--tune-force-n -1", "--tune-mm 0", "--ties-per-point -1"}) {
    const auto r =
        run_cli("-q pipeline --image " + (phantom_dir() / "ct.nii.gz").string() + " --seed-ras " +
                seed_ras() + " " + bad + " --out " + (out.path() / "p").string());
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find(std::string(bad).substr(0, 12)), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out.path() / "p")) << bad;
  }
}

namespace {

void write_text(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

// A pipeline that fails once segment, medial and build are done: a scenario file that is there
// but is not a scenario.
medspring::test::RunResult failing_pipeline(const fs::path& out) {
  static TempDir dir("medspring-cli-scenario");
  const fs::path bad = dir / "not_a_scenario.json";
  write_text(bad, "{\"format\": \"something else\"}");
  return run_cli("-q pipeline --image " + (phantom_dir() / "ct.nii.gz").string() + " --seed-ras " +
                 seed_ras() + " --no-tune --no-figures --scenarios " + bad.string() + " --out " +
                 out.string());
}

}  // namespace

TEST(CliErrors, APipelineThatFailsLateLeavesItsFolderAsItWas) {
  TempDir out("medspring-cli-out");
  // A new folder: nothing is left of the stages that finished.
  const fs::path fresh = out.path() / "fresh";
  auto r = failing_pipeline(fresh);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("not_a_scenario.json"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(fresh)) << "partial results left in " << fresh;

  // A previous run's results stay whole, and files that are not the pipeline's stay.
  const fs::path p = out.path() / "p";
  write_text(p / "pipeline.json", "previous run");
  write_text(p / "segment" / "surface.ply", "previous surface");
  write_text(p / "notes.txt", "mine");
  r = failing_pipeline(p);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_EQ(slurp(p / "pipeline.json"), "previous run");
  EXPECT_EQ(slurp(p / "segment" / "surface.ply"), "previous surface");
  EXPECT_FALSE(fs::exists(p / "segment" / "mask.nii.gz"))
      << "the failed run's segmentation was kept";
  EXPECT_FALSE(fs::exists(p / "medial"));
  EXPECT_FALSE(fs::exists(p / "untuned"));
  EXPECT_EQ(slurp(p / "notes.txt"), "mine");
  EXPECT_FALSE(fs::exists(p / ".medspring-previous"));

  // A run interrupted while its results were aside: the next run puts them back first.
  fs::remove(p / "pipeline.json");
  write_text(p / ".medspring-previous" / "pipeline.json", "before the interruption");
  write_text(p / "pipeline.json", "half of the interrupted run");
  r = failing_pipeline(p);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_EQ(slurp(p / "pipeline.json"), "before the interruption");
  EXPECT_FALSE(fs::exists(p / ".medspring-previous"));
}
