// The comparison with the finite-element reference, on a synthetic organ: what it measures
// (the FEM scores itself zero, the calibration lands, the curves and files), the surroundings
// and the support, and the inputs it refuses.

#include <gtest/gtest.h>

#include <array>
#include <map>
#include <sstream>

#include "expect_input_error.hpp"
#include "medial/shapes.hpp"
#include "medspring/hybrid/hybrid_model.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/validate/validate.hpp"

namespace medspring {
namespace {

const Vec3 kAxes(14, 18, 40);  // mm, long along z (superior), like a kidney

const SpringModel& ellipsoid_hybrid() {
  static const SpringModel model = [] {
    const Mask mask =
        test::shape_mask(-kAxes - Vec3::Constant(4), kAxes + Vec3::Constant(4), Vec3(1.5, 1.5, 1.5),
                         [](const Vec3& p) { return p.cwiseQuotient(kAxes).squaredNorm() <= 1.0; });
    TriMesh surface = make_icosphere(2, 1.0);  // 162 points
    for (Vec3& v : surface.vertices) v = v.cwiseProduct(kAxes);
    return build_hybrid_model(surface, build_medial(mask, &surface, MedialOptions{}),
                              HybridOptions{});
  }();
  return model;
}

ValidateOptions quick_options() {
  ValidateOptions o;
  o.refine = 0;
  o.refine_local = 0;
  o.fractions = {0.5, 1.0};
  o.calibration_fraction = 0.5;
  o.push_fraction =
      0.1;  // a slender organ on soft surroundings: a third of its height would buckle it
  return o;
}

const ValidationResult& quick_result() {
  static const ValidationResult r = validate_against_fem(
      ellipsoid_hybrid(), surface_only_of(ellipsoid_hybrid()), quick_options());
  return r;
}

TEST(Validate, SurfaceOnlyModelIsTheHybridsSurfaceAndItsSprings) {
  const SpringModel& h = ellipsoid_hybrid();
  const SpringModel s = surface_only_of(h);
  EXPECT_EQ(s.num_points(), h.surface_points);
  EXPECT_EQ(s.surface_faces, h.surface_faces);
  EXPECT_EQ(s.count(SpringFamily::Tie) + s.count(SpringFamily::Skeleton), 0);
  EXPECT_GT(s.count(SpringFamily::Structural), 0);
  EXPECT_LE(s.count(SpringFamily::Structural), h.count(SpringFamily::Structural));
  int surface_returns = 0;
  for (const Spring& sp : h.springs)
    surface_returns += sp.family == SpringFamily::Return && sp.points[0] < h.surface_points;
  EXPECT_EQ(s.count(SpringFamily::Return), surface_returns);
  EXPECT_TRUE(validate_model(s).empty()) << validate_model(s);
  EXPECT_EQ(without_return_springs(h).count(SpringFamily::Return), 0);
}

TEST(Validate, ScoresEachModelAgainstTheFem) {
  const ValidationResult& r = quick_result();
  ASSERT_EQ(r.scenarios.size(), 3u);
  EXPECT_TRUE(validate_tet_mesh(r.fem_mesh).empty());
  EXPECT_EQ(r.fem_mesh.surface_points, ellipsoid_hybrid().surface_points);
  for (const ScenarioValidation& s : r.scenarios) {
    ASSERT_EQ(s.scores.size(), 2u) << s.name;
    for (size_t j = 0; j < s.scores.size(); ++j) {
      EXPECT_GT(s.peak_fem_mm[j], 0.1) << s.name << ": the load moves the organ";
      EXPECT_EQ(s.scores[j][0].rms_error_mm, 0) << "the FEM is the reference";
      for (int k = 1; k < 3; ++k) {
        const ModelScore& m = s.scores[j][k];
        EXPECT_TRUE(std::isfinite(m.rms_error_mm) && std::isfinite(m.volume_change)) << s.name;
        EXPECT_GT(m.rms_error_mm, 0) << s.name;
        EXPECT_LE(m.rms_error_mm, m.max_error_mm + 1e-12) << s.name;
        EXPECT_NEAR(m.rms_error_rel, m.rms_error_mm / s.peak_fem_mm[j], 1e-9) << s.name;
      }
    }
    // Twice the load, more of everything (all three curves rise).
    for (int k = 0; k < 3; ++k) {
      EXPECT_GT(s.scores[1][k].displacement_mm, s.scores[0][k].displacement_mm)
          << s.name << " " << kValidatedModels[k];
      EXPECT_GT(s.scores[1][k].load, s.scores[0][k].load) << s.name << " " << kValidatedModels[k];
    }
  }
  // A nearly incompressible solid (nu = 0.45) keeps its volume within a couple of percent.
  EXPECT_LT(std::abs(r.scenarios[0].scores[1][0].volume_change), 0.02);
}

TEST(Validate, KeepsEachModelsSurfaceDisplacementWhoseDifferenceIsTheScore) {
  const ValidationResult& r = quick_result();
  const size_t m = ellipsoid_hybrid().surface_points;
  ASSERT_EQ(r.surface_points.size(), m);
  EXPECT_EQ(r.surface_faces, ellipsoid_hybrid().surface_faces);
  for (const ScenarioValidation& s : r.scenarios)
    for (int k = 0; k < 2; ++k) {
      ASSERT_EQ(s.model_displacement[k].size(), m);
      double sum = 0, peak = 0;
      for (size_t i = 0; i < m; ++i) {
        sum += (s.model_displacement[k][i] - s.fem_displacement[i]).squaredNorm();
        peak = std::max(peak, s.model_displacement[k][i].norm());
      }
      EXPECT_NEAR(1e3 * std::sqrt(sum / m), s.scores.back()[k + 1].rms_error_mm, 1e-9)
          << s.name << " " << k;
      EXPECT_GT(peak, 0) << s.name << " " << k;  // it moved
    }
}

TEST(Validate, AVolumeTermTakesTheFemsBulkModulusAndBringsTheVolumeChangeToTheFems) {
  // The hybrid has a volume term by default, the surface-only model none; validate gives the
  // term the FEM's own bulk modulus K = lambda + 2 mu / 3 (E 5 kPa, nu 0.45: 16.7 kPa).
  ASSERT_GT(ellipsoid_hybrid().volume_modulus, 0);
  const ValidationResult& r = quick_result();
  EXPECT_NEAR(r.summary["models"]["hybrid_volume_modulus_pa"].get<double>(),
              5e3 / (3 * (1 - 2 * 0.45)), 1e-6);
  EXPECT_EQ(r.summary["models"]["surface_only_volume_modulus_pa"].get<double>(), 0.0);
  // The same hybrid without the term, in the global force: its volume change is further from
  // the FEM's. Measured on this slender organ: FEM -1.5%, hybrid -4.1% with the term, -11.4%
  // without (on the kidney: -0.6%, -0.4% and -4.4%).
  SpringModel plain = ellipsoid_hybrid();
  set_volume_modulus(plain, 0);
  ValidateOptions o = quick_options();
  o.scenarios = {"global-force"};
  const ValidationResult without = validate_against_fem(plain, surface_only_of(plain), o);
  const double fem = r.scenarios[0].scores.back()[0].volume_change;
  const double with_term = r.scenarios[0].scores.back()[1].volume_change;
  const double no_term = without.scenarios[0].scores.back()[1].volume_change;
  EXPECT_NEAR(without.scenarios[0].scores.back()[0].volume_change, fem, 1e-12) << "the same FEM";
  EXPECT_LT(std::abs(with_term - fem), 0.75 * std::abs(no_term - fem));
}

TEST(Validate, CalibrationMatchesTheFemsPushAtItsLoad) {
  const ValidationResult& r = quick_result();
  const ScenarioValidation& gf = r.scenarios[0];
  ASSERT_EQ(gf.name, "global-force");
  ASSERT_EQ(gf.load_kind, "force");
  const double fem = gf.scores[0][0].displacement_mm;
  for (int k = 1; k < 3; ++k) {
    EXPECT_NEAR(gf.scores[0][k].displacement_mm, fem, 0.006 * fem) << kValidatedModels[k];
    EXPECT_DOUBLE_EQ(gf.scores[0][k].load, gf.scores[0][0].load) << "the same force on all three";
  }
  const nlohmann::json& cal = r.summary["calibration"];
  EXPECT_GT(cal["hybrid"]["scale"].get<double>(), 0);
  EXPECT_GT(cal["surface_only"]["trials"].size(), 0u);
}

TEST(Validate, TheShapeFitBringsEachModelsFieldClosestToTheFemsAtTheCalibrationLoad) {
  // The second factor (the hybrid's spokes, the surface-only model's angular springs) is chosen
  // among the fits tried, each with its push matched, for the field closest to the FEM's; the
  // factor 1 is among them, so the fit is never further than one factor alone.
  const ValidationResult& r = quick_result();
  const ScenarioValidation& gf = r.scenarios[0];
  for (int k = 1; k < 3; ++k) {
    const char* key = kValidatedModels[k];
    const nlohmann::json& shape = r.summary["calibration"][key]["shape"];
    ASSERT_TRUE(shape.is_object()) << key;
    EXPECT_EQ(shape["family"].get<std::string>(), k == 1 ? "tie" : "angular");
    double best = 1e300, at_one = -1;
    for (const nlohmann::json& f : shape["fits"]) {
      if (!f["converged"].get<bool>()) {
        EXPECT_TRUE(f["field_rms_error_mm"].is_null()) << key;
        continue;
      }
      best = std::min(best, f["field_rms_error_mm"].get<double>());
      if (f["factor"].get<double>() == 1.0) at_one = f["field_rms_error_mm"].get<double>();
    }
    EXPECT_GE(shape["fits"].size(), 4u) << key;
    EXPECT_EQ(shape["field_rms_error_mm"].get<double>(), best) << key;
    ASSERT_GE(at_one, 0) << key << ": the factor 1 is tried";
    EXPECT_LE(best, at_one) << key;
    // The score at the calibration load is that same field.
    EXPECT_NEAR(gf.scores[0][k].rms_error_mm, best, 1e-3 * best + 1e-6) << key;
  }
  // Without it, one factor: no shape, and the field at the calibration load is no closer.
  ValidateOptions o = quick_options();
  o.scenarios = {"global-force"};
  o.fit_shape = false;
  const ValidationResult one =
      validate_against_fem(ellipsoid_hybrid(), surface_only_of(ellipsoid_hybrid()), o);
  for (int k = 1; k < 3; ++k) {
    EXPECT_FALSE(one.summary["calibration"][kValidatedModels[k]].contains("shape"));
    EXPECT_GE(one.scenarios[0].scores[0][k].rms_error_mm, gf.scores[0][k].rms_error_mm - 1e-9)
        << kValidatedModels[k];
  }
}

TEST(Validate, WritesOneCsvRowPerScenarioFractionAndModelAndAPlot) {
  const ValidationResult& r = quick_result();
  std::istringstream csv(validation_csv(r));
  std::string line;
  int rows = 0;
  std::getline(csv, line);
  EXPECT_EQ(line.rfind("scenario,fraction,model,load", 0), 0u);
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 3 * 2 * 3);
  const RgbImage plot = force_displacement_plot(r.scenarios[1]);
  EXPECT_GT(plot.width, 0);
  for (const char* key : {"global-force", "grasp", "probe"})
    for (const char* model : kValidatedModels)
      for (const char* field : {"rms_error_rel", "max_error_mm", "volume_change"})
        EXPECT_TRUE(r.summary["scenarios"][key][model].contains(field))
            << key << " " << model << " " << field;
}

TEST(Validate, AModelWithoutSurroundingsStandsOnASupport) {
  // (The surface-only model stands in for both: what is tested is the support.)
  const SpringModel bare = without_return_springs(surface_only_of(ellipsoid_hybrid()));
  ValidateOptions o = quick_options();
  o.scenarios = {"grasp"};
  o.fit_shape =
      false;  // the bare surface buckles at the calibration load when its bending is softened
  const ValidationResult r = validate_against_fem(bare, bare, o);
  // The grasp pulls the front out, so the organ is held at the back.
  EXPECT_EQ(r.summary["scenarios"]["grasp"]["support"]["pole"], "posterior");
  EXPECT_GT(r.summary["scenarios"]["grasp"]["support"]["points"].get<int>(), 3);
  EXPECT_GT(r.scenarios[0].peak_fem_mm.back(), 1.0);
}

TEST(Validate, AFinerFemMeshHoldsTheGraspsWholeRegion) {
  // The grasp's region is a ball around the anterior pole: on the refined surface the FEM holds
  // every node within it, not only the model's points there (which would pull one node of a
  // fine mesh: a point load, whose answer depends on the mesh).
  ValidateOptions o = quick_options();
  o.refine = 1;
  o.fractions = {1.0};
  o.calibration_fraction = 1.0;
  o.scenarios = {"grasp"};
  o.fit_shape = false;
  const ValidationResult r =
      validate_against_fem(ellipsoid_hybrid(), surface_only_of(ellipsoid_hybrid()), o);
  const nlohmann::json& held = r.summary["scenarios"]["grasp"]["held"];
  const int model_points = held["model_points"].get<int>(),
            fem_nodes = held["fem_nodes"].get<int>();
  ASSERT_GE(model_points, 1);
  EXPECT_GT(fem_nodes, model_points);
  // The grasp moves by the grasp's offset, and nothing on the surface moves further.
  EXPECT_NEAR(r.scenarios[0].peak_fem_mm.back(), r.scenarios[0].scores.back()[0].displacement_mm,
              1e-6);
}

TEST(Validate, RefiningNearTheToolsSplitsTheirRegionsAndKeepsTheSurfaceClosed) {
  ValidateOptions o = quick_options();
  o.fractions = {1.0};
  o.calibration_fraction = 1.0;
  o.scenarios = {"grasp"};
  o.fit_shape = false;
  const ValidationResult coarse =
      validate_against_fem(ellipsoid_hybrid(), surface_only_of(ellipsoid_hybrid()), o);
  o.refine_local = 2;
  const ValidationResult fine =
      validate_against_fem(ellipsoid_hybrid(), surface_only_of(ellipsoid_hybrid()), o);
  const TetMesh &a = coarse.fem_mesh, &b = fine.fem_mesh;
  // More triangles, but far fewer than splitting them all twice.
  EXPECT_GT(b.boundary.size(), a.boundary.size() + 20);
  EXPECT_LT(b.boundary.size(), 4 * a.boundary.size());
  // Closed and consistently wound: each edge in two triangles, once each way.
  std::map<std::pair<int, int>, int> directed;
  for (const Face& f : b.boundary)
    for (int k = 0; k < 3; ++k) ++directed[{f[k], f[(k + 1) % 3]}];
  for (const auto& [e, n] : directed) {
    EXPECT_EQ(n, 1);
    EXPECT_EQ(directed.count({e.second, e.first}), 1u);
  }
  // Split in the triangles' planes: the same solid.
  const auto enclosed = [](const TetMesh& t) {
    double v = 0;
    for (const Face& f : t.boundary) v += t.nodes[f[0]].dot(t.nodes[f[1]].cross(t.nodes[f[2]])) / 6;
    return v;
  };
  EXPECT_NEAR(enclosed(b), enclosed(a), 1e-9 * enclosed(a));
  // Where the grasp holds: more of the finer mesh's nodes in its region.
  EXPECT_GT(fine.summary["scenarios"]["grasp"]["held"]["fem_nodes"].get<int>(),
            coarse.summary["scenarios"]["grasp"]["held"]["fem_nodes"].get<int>());
  EXPECT_EQ(fine.summary["fem"]["refine_local"].get<int>(), 2);
  EXPECT_TRUE(fine.summary["scenarios"]["grasp"]["converged"]["fem"].get<bool>());
  o.refine_local = 4;
  test::expect_input_error(
      [&] { validate_against_fem(ellipsoid_hybrid(), surface_only_of(ellipsoid_hybrid()), o); },
      {"--refine-local", "0 to 3"});
}

TEST(Validate, RefusesInputsThatCannotBeCompared) {
  const SpringModel& h = ellipsoid_hybrid();
  SpringModel other = surface_only_of(h);
  other.rest_positions[0] += 1e-3;
  test::expect_input_error([&] { validate_against_fem(h, other, quick_options()); },
                           {"--surface-only", "surface"});
  ValidateOptions o = quick_options();
  o.calibration_fraction = 0.3;
  test::expect_input_error([&] { validate_against_fem(h, surface_only_of(h), o); },
                           {"--calibrate-at"});
  o = quick_options();
  o.fractions = {1.0, 0.5};
  test::expect_input_error([&] { validate_against_fem(h, surface_only_of(h), o); },
                           {"--fractions", "ascending"});
  o = quick_options();
  o.poisson = 0.5;
  test::expect_input_error([&] { validate_against_fem(h, surface_only_of(h), o); }, {"Poisson"});
  o = quick_options();
  o.scenarios = {"no-such-scenario"};
  test::expect_input_error([&] { validate_against_fem(h, surface_only_of(h), o); },
                           {"no-such-scenario"});
}

}  // namespace
}  // namespace medspring
