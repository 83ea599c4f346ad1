// `medspring validate` on the phantom kidney: its files, its JSON, and clear refusals.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "e2e/phantom_models.hpp"
#include "medspring/mesh/io/vtk_polydata.hpp"
#include "test_support.hpp"

using namespace medspring;
using medspring::test::models;
using medspring::test::run_cli;
using medspring::test::slurp;
using medspring::test::TempDir;
namespace fs = std::filesystem;

TEST(CliValidate, WritesTheComparisonAndItsPictures) {
  ASSERT_TRUE(models().ok) << models().log;
  TempDir dir("medspring-validate");
  const std::string out = (dir / "val").string();
  const auto r =
      run_cli("-q validate --model " + models().hybrid.string() + " --surface-only " +
              models().surface.string() + " --out " + out +
              " --refine 0 --refine-local 0 --fractions 0.5,1 --calibrate-at 0.5 --json");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(slurp(fs::path(out) / "validation.json"));
  EXPECT_EQ(j["format"], "medspring-validation");
  for (const char* s : {"global-force", "grasp", "probe"}) {
    for (const char* m : {"hybrid", "surface_only", "fem"}) {
      EXPECT_TRUE(j["scenarios"][s][m]["rms_error_rel"].is_number()) << s << " " << m;
      EXPECT_TRUE(j["scenarios"][s][m]["max_error_mm"].is_number()) << s << " " << m;
      EXPECT_TRUE(j["scenarios"][s][m]["volume_change"].is_number()) << s << " " << m;
    }
    EXPECT_TRUE(fs::exists(fs::path(out) / ("force_displacement_" + std::string(s) + ".png"))) << s;
    EXPECT_EQ(slurp(fs::path(out) / ("fem_" + std::string(s) + ".vtk")).rfind("# vtk DataFile", 0),
              0u)
        << s;
    // The surface with each model's displacement and error: its points are the model's.
    std::istringstream vtp(slurp(fs::path(out) / ("surface_" + std::string(s) + ".vtp")));
    const PolyData surface = read_polydata(vtp, s);
    EXPECT_EQ(surface.points.size(), j["models"]["surface_points"].get<size_t>()) << s;
    EXPECT_FALSE(surface.triangles.empty()) << s;
  }
  // The support all three stand on, global-force's real push beside its target, and whether
  // each solve converged and each surface stayed free of itself.
  EXPECT_EQ(j["support"]["pole"], "posterior");
  EXPECT_GE(j["support"]["points"].get<int>(), 3);
  EXPECT_NEAR(j["support"]["fem_stiffness_n_per_m"].get<double>(),
              j["support"]["stiffness_n_per_m"].get<double>(),
              1e-6 * j["support"]["stiffness_n_per_m"].get<double>());
  for (const char* key : {"push_mm", "target_push_mm", "floor_push_mm", "peak_mm", "force_n"})
    EXPECT_TRUE(j["global_force"][key].is_number()) << key;
  for (const char* s : {"global-force", "grasp", "probe"})
    for (const char* m : {"hybrid", "surface_only", "fem"}) {
      EXPECT_TRUE(j["scenarios"][s]["converged"][m].is_boolean()) << s << " " << m;
      EXPECT_TRUE(j["scenarios"][s]["self_intersecting"][m].is_boolean()) << s << " " << m;
    }
  EXPECT_FALSE(j["scenarios"]["global-force"]["self_intersecting"]["fem"].get<bool>());
  EXPECT_TRUE(j["scenarios"]["grasp"]["grasp_area_mm2"]["fem"].is_number());
  EXPECT_TRUE(fs::exists(fs::path(out) / "validation.csv"));
  // --json prints the same summary.
  EXPECT_NE(r.output.find("\"medspring-validation\""), std::string::npos);
}

TEST(CliValidate, RefusesBadInputsWithAMessageAndNoFiles) {
  ASSERT_TRUE(models().ok) << models().log;
  TempDir dir("medspring-validate");
  const std::string out = (dir / "val").string();
  const std::string model = " --model " + models().hybrid.string() + " --out " + out;
  struct Case {
    std::string args, message;
  };
  for (const Case& c :
       {Case{" --E -5", "Young's modulus"}, Case{" --nu 0.5", "Poisson"},
        Case{" --material rubber", "rubber"}, Case{" --scenario nowhere.json", "nowhere.json"},
        Case{" --fractions 0.5,x", "--fractions"}, Case{" --refine 9", "--refine"},
        Case{" --refine-local 5", "--refine-local"}, Case{" --support-pole nowhere", "nowhere"},
        Case{" --support-radius 0", "--support-radius"},
        Case{" --support-modulus -1", "--support-modulus"},
        Case{" --min-push 0.9", "--min-push"}}) {
    const auto r = run_cli("-q validate" + model + c.args);
    EXPECT_NE(r.status, 0) << c.args;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.args << ": " << r.output;
    EXPECT_FALSE(fs::exists(fs::path(out) / "validation.json")) << c.args;
  }
  const auto missing =
      run_cli("-q validate --model " + (dir / "none.json").string() + " --out " + out);
  EXPECT_NE(missing.status, 0);
  EXPECT_NE(missing.output.find("none.json"), std::string::npos) << missing.output;
}
