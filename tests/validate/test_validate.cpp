// The comparison with the finite-element reference, on a synthetic organ: what it measures
// (the FEM scores itself zero, the calibration lands, the curves and files), the surroundings
// and the support, and the inputs it refuses.

#include <gtest/gtest.h>

#include <array>
#include <map>
#include <sstream>

#include "expect_input_error.hpp"
#include "medial/shapes.hpp"
#include "medspring/fem/statics.hpp"
#include "medspring/hybrid/hybrid_model.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/scenario/scenario.hpp"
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
  // A slender organ on a small patch: a third of its height would tip it over its bed, and the
  // hybrid, calibrated far softer than its springs as built, collapses from 0.1 of it.
  o.push_fraction = 0.06;
  o.min_push_fraction = 0.03;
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

TEST(Validate, EverySolveConvergesAndTheFemNeverPassesThroughItself) {
  const ValidationResult& r = quick_result();
  EXPECT_TRUE(r.calibration_converged);
  for (int k = 1; k < 3; ++k)
    EXPECT_TRUE(r.summary["calibration"][kValidatedModels[k]]["converged"].get<bool>())
        << kValidatedModels[k];
  for (const ScenarioValidation& s : r.scenarios)
    for (int k = 0; k < 3; ++k) {
      EXPECT_TRUE(s.converged[k]) << s.name << " " << kValidatedModels[k];
      EXPECT_EQ(r.summary["scenarios"][s.name]["converged"][kValidatedModels[k]].get<bool>(),
                s.converged[k]);
    }
  // The FEM's surface has self-contact: no scored state of it crosses itself (a spring model's
  // may, and is flagged).
  for (const ScenarioValidation& s : r.scenarios) {
    for (const auto& per_fraction : s.scores) EXPECT_EQ(per_fraction[0].self_intersections, 0);
    EXPECT_FALSE(r.summary["scenarios"][s.name]["self_intersecting"]["fem"].get<bool>());
  }
}

TEST(Validate, GlobalForceIsSizedOnTheFemsRealPushAndReportsIt) {
  const ValidationResult& r = quick_result();
  const nlohmann::json& g = r.summary["global_force"];
  const double height = g["height_mm"].get<double>(), push = g["push_mm"].get<double>();
  EXPECT_NEAR(height, 2 * kAxes.z(), 0.5);
  EXPECT_NEAR(g["target_push_mm"].get<double>(), 0.06 * height, 1e-9);
  EXPECT_GE(push, g["floor_push_mm"].get<double>());
  EXPECT_NEAR(push, g["target_push_mm"].get<double>(), 0.1 * g["target_push_mm"].get<double>());
  EXPECT_NEAR(push, r.scenarios[0].scores.back()[0].displacement_mm, 1e-9);
  EXPECT_NEAR(g["peak_mm"].get<double>(), r.scenarios[0].peak_fem_mm.back(), 1e-9);
  EXPECT_NEAR(g["force_n"].get<double>(), r.scenarios[0].scores.back()[0].load, 1e-12);
}

TEST(Validate, TheHybridOnAPatchWithoutReturnSpringsSolvesToEquilibrium) {
  // The statics of validate's spring models: no return springs, held by a small elastic patch
  // at the back, a force on the top that tips it on the patch. Its exact tangent is indefinite
  // on the way; the projected one leaves out the clusters' rotation coupling, and Newton on it
  // crawled (the residual 5e-2 after 300 iterations); the shifted exact one converges.
  const SpringModel model = without_return_springs(ellipsoid_hybrid());
  Region patch;
  patch.kind = Region::Kind::Pole;
  patch.pole = "posterior";
  patch.radius_mm = 15;
  const std::vector<int> pts = select_region(model, patch, "patch");
  std::vector<Vec3> anchors;
  for (int i : pts) anchors.push_back(model.rest_positions.segment<3>(3 * i));
  const SpringEnergy springs(model);
  const AnchoredEnergy energy(springs, pts, std::vector<double>(pts.size(), 300.0 / pts.size()),
                              anchors);
  Region top;
  top.kind = Region::Kind::Pole;
  top.pole = "superior";
  top.radius_mm = 12;
  StaticLoads loads;
  loads.force = Eigen::VectorXd::Zero(3 * model.num_points());
  const std::vector<int> loaded = select_region(model, top, "top");
  for (int i : loaded) loads.force[3 * i + 2] = -0.5 / loaded.size();
  const StaticResult r = solve_static(energy, loads, model.rest_positions, {}, "hybrid on a patch");
  EXPECT_TRUE(r.converged) << "residual " << r.residual << " after " << r.iterations;
  EXPECT_LE(r.residual, 1e-6);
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

TEST(Validate, TheThreeModelsStandOnTheSameSupportAndNothingInsideIsAnchored) {
  const ValidationResult& r = quick_result();
  const OrganSupport& s = r.support;
  const SpringModel& h = ellipsoid_hybrid();
  const int m = h.surface_points;
  EXPECT_EQ(s.pole, "posterior");
  ASSERT_GE(s.points.size(), 3u);
  // The patch is the surface around the posterior pole, each point's share of its stiffness
  // its share of the area, the whole that of a circular patch of the tissue's modulus.
  double ymax = -1e300, total = 0;
  for (int i = 0; i < m; ++i) ymax = std::max(ymax, h.rest_positions[3 * i + 1]);
  for (int i : s.points) {
    EXPECT_GT(h.rest_positions[3 * i + 1], ymax - 0.3 * 0.08 - 1e-9) << i;
    EXPECT_GT(s.stiffness[i], 0) << i;
    total += s.stiffness[i];
  }
  int stiff = 0;
  for (double k : s.stiffness) stiff += k > 0;
  EXPECT_EQ(stiff, static_cast<int>(s.points.size())) << "nothing off the patch";
  EXPECT_NEAR(total, s.total, 1e-9 * s.total);
  EXPECT_NEAR(s.total, 2 * 5e3 * std::sqrt(s.area / M_PI) / (1 - 0.45 * 0.45), 1e-9 * s.total);
  // The FEM (not refined here: its surface nodes are the model's points) stands on the same
  // springs at the same points, and on nothing else.
  ASSERT_EQ(r.fem_support_stiffness.size(), static_cast<size_t>(r.fem_mesh.num_nodes()));
  for (int i = 0; i < r.fem_mesh.num_nodes(); ++i)
    EXPECT_NEAR(r.fem_support_stiffness[i], i < m ? s.stiffness[i] : 0.0, 1e-9 * s.total) << i;
  EXPECT_NEAR(r.summary["support"]["fem_stiffness_n_per_m"].get<double>(), s.total, 1e-9 * s.total);
  // The spring models' own return springs (the atoms' too) are left out of the comparison.
  EXPECT_GT(h.count(SpringFamily::Return), 0);
  EXPECT_NE(r.summary["models"]["surroundings"].get<std::string>().find("left out"),
            std::string::npos);
}

TEST(Validate, OnAFinerFemMeshTheSupportKeepsItsStiffnessAndTheGraspItsArea) {
  ValidateOptions o = quick_options();
  o.refine = 1;
  o.refine_local = 2;
  o.fractions = {1.0};
  o.calibration_fraction = 1.0;
  o.scenarios = {"grasp"};
  o.fit_shape = false;
  const ValidationResult r =
      validate_against_fem(ellipsoid_hybrid(), surface_only_of(ellipsoid_hybrid()), o);
  // The patch's springs spread over the finer boundary by area: the same total stiffness.
  double fem_total = 0;
  for (double k : r.fem_support_stiffness) fem_total += k;
  EXPECT_NEAR(fem_total, r.support.total, 0.02 * r.support.total);
  // The FEM holds its nodes in the share of the surface of the model's grasped points: more
  // nodes, the same area within 10%.
  const ScenarioValidation& g = r.scenarios[0];
  const nlohmann::json& held = r.summary["scenarios"]["grasp"]["held"];
  ASSERT_GE(held["model_points"].get<int>(), 1);
  EXPECT_GT(held["fem_nodes"].get<int>(), held["model_points"].get<int>());
  ASSERT_GT(g.grasp_area_mm2[1], 0);
  EXPECT_EQ(g.grasp_area_mm2[1], g.grasp_area_mm2[2]);
  EXPECT_NEAR(g.grasp_area_mm2[0], g.grasp_area_mm2[1], 0.1 * g.grasp_area_mm2[1])
      << "FEM " << g.grasp_area_mm2[0] << " mm^2, spring models " << g.grasp_area_mm2[1] << " mm^2";
  // The grasp moves by the grasp's offset, and nothing on the surface moves further.
  EXPECT_NEAR(g.peak_fem_mm.back(), g.scores.back()[0].displacement_mm, 1e-6);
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
  // A surface point pushed through to the far side (on the surface-only model: its springs keep
  // only lengths, so the model stays valid otherwise).
  SpringModel crossed = surface_only_of(h);
  crossed.rest_positions.head<3>() *= -1.5;
  test::expect_input_error([&] { validate_against_fem(crossed, crossed, quick_options()); },
                           {"--model", "crosses or folds"});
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
