#pragma once
/// @file validate.hpp
/// @brief The spring models against the finite-element reference (`medspring validate`).
///
/// All three models, the hybrid, the surface-only model and the FEM, solve the same physical
/// problem to static equilibrium with the same Newton solver (fem/statics.hpp):
///   - the same loads, resolved from the scenario on the model's surface points, which are also
///     the FEM mesh's first nodes: a force spreads as in the simulation (by mass times the
///     region's falloff) and the FEM takes it as the traction it implies, piecewise linear over
///     the surface, integrated consistently over its finer boundary (the same total); a probe is
///     a rigid sphere at the point of its path deepest from where it starts;
///   - the same grasp: the spring models hold their points of the grasp's region at the path's
///     largest offset, and the FEM holds the nodes of its finer boundary that lie in those
///     points' share of the surface (each node goes with the surface point of its largest
///     barycentric weight), so the two grasp the same area;
///   - the same surroundings: an elastic patch, zero-length springs to the rest positions on the
///     surface within a radius of one pole (the organ's bed; posterior by default), its total
///     stiffness that of a circular patch of the surroundings' Young's modulus on an elastic
///     half-space, 2 E_s a / (1 - nu^2), spread over the patch by area (organ_support()); the
///     spring models' own return springs, the atoms' included, are left out, so nothing is
///     anchored inside the organ and all three stand on the same springs;
///   - the FEM's surface may not pass through itself (self_contact.hpp's penalty); the spring
///     models have no self-contact, and every scored state of all three is checked for crossing
///     triangles: a spring model that passes through itself is scored and flagged;
///   - global-force's load is sized on the FEM: its small-load stiffness scaled to the wanted push,
///     and raised where the FEM's real push at the full load falls short of a floor.
/// Each scenario is solved at fractions of its load (continuing from the last), which gives the
/// force-displacement curves. Before comparing, both spring models are calibrated to the FEM
/// at one fraction of the global-force load: one factor over all their springs matches the
/// FEM's push (the calibrator of tune.hpp), and, with `fit_shape`, a second factor on one
/// family relative to the rest (the hybrid's spokes, the surface-only model's angular springs)
/// is chosen, each with its push matched, to bring the surface's displacement field closest to
/// the FEM's at that load. A model's volume term takes the FEM's bulk modulus; nothing else is
/// fitted, and the other loads and scenarios are predictions. Every solve's convergence is
/// reported (ScenarioValidation::converged).

#include <array>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "medspring/core/png.hpp"
#include "medspring/fem/elasticity.hpp"
#include "medspring/fem/tet_mesh.hpp"
#include "medspring/model/spring_model.hpp"

namespace medspring {

struct ValidateOptions {
  double young_pa = 5e3;  ///< Young's modulus of the FEM (Pa)
  double poisson = 0.45;  ///< Poisson's ratio of the FEM
  Material material = Material::NeoHookean;
  std::vector<std::string> scenarios = {"global-force", "grasp",
                                        "probe"};  ///< presets or scenario files
  int refine = 1;  ///< FEM surface: each level splits every triangle in four, in its plane
  int refine_local =
      2;  ///< and this many more near each probe's path and grasp's region (red-green)
  double max_radius_edge = 1.5;  ///< TetGen's quality bounds
  double min_dihedral_deg = 12;
  std::vector<double> fractions = {0.25, 0.5, 0.75, 1.0};  ///< of each scenario's load, ascending
  double calibration_fraction = 0.25;  ///< of the global-force load; one of `fractions`
  double push_fraction =
      1.0 / 3.0;  ///< global-force's load pushes the FEM's top by about this of the height
  double min_push_fraction = 0.25;  ///< and the FEM's real push is at least this of the height
  std::string support_pole = "posterior";  ///< where the organ's bed holds it
  double support_radius = 0.3;             ///< the patch's radius, of the organ's largest extent
  double support_young_ratio = 1.0;        ///< the surroundings' Young's modulus over the organ's
  bool fit_shape = true;  ///< also fit the second factor (spokes or angular springs) to the field
  int threads = 1;        ///< for the FEM's element loops (results do not depend on it)
};

/// @brief How far one model is from the FEM at one load.
struct ModelScore {
  double rms_error_mm = 0;   ///< RMS over the surface points of |u - u_fem|
  double rms_error_rel = 0;  ///< that over the FEM's peak surface displacement
  double max_error_mm = 0;
  double volume_change = 0;  ///< enclosed volume, relative to rest
  double load = 0;           ///< the scenario's load measure: force (N) on the tool or region
  double displacement_mm =
      0;  ///< and the matching displacement (the region's mean push, the tool's travel)
  double max_error_rel = 0;    ///< max_error_mm over the FEM's peak surface displacement
  int self_intersections = 0;  ///< pairs of the deformed surface's triangles that cross
};

/// @brief The surroundings all three models stand on: zero-length springs from the surface
/// points of a patch to their rest positions.
struct OrganSupport {
  std::string pole;
  std::vector<int> points;        ///< surface points of the patch
  std::vector<double> stiffness;  ///< per surface point (N/m; zero off the patch)
  double area = 0;                ///< the patch's area (m^2): its points' shares of the surface
  double modulus_pa = 0;          ///< the surroundings' Young's modulus
  double total = 0;               ///< the patch's total stiffness (N/m)
};

/// @brief The support patch of `options` on `model`'s surface.
/// @throws InputError for a bad pole, radius or modulus, or a patch of fewer than three points
OrganSupport organ_support(const SpringModel& model, const ValidateOptions& options);

/// @brief Models compared, in this order everywhere.
inline const std::array<const char*, 3> kValidatedModels = {"fem", "hybrid", "surface_only"};

struct ScenarioValidation {
  std::string name;
  std::string load_kind;  ///< "force", "grasp" or "probe"
  std::vector<double> fractions;
  std::vector<std::array<ModelScore, 3>> scores;  ///< per fraction, per model
  std::vector<double> peak_fem_mm;                ///< per fraction
  std::array<bool, 3> converged{};                ///< per model: every solve of the scenario
  std::array<double, 3> grasp_area_mm2{};  ///< per model: the area a grasp holds (0: no grasp)
  std::vector<Vec3> fem_displacement;      ///< per FEM node at the full load (m)
  std::array<std::vector<Vec3>, 2>
      model_displacement;  ///< hybrid, surface-only: per surface point at the full load (m)
};

struct ValidationResult {
  TetMesh fem_mesh;
  OrganSupport support;
  std::vector<double> fem_support_stiffness;  ///< per FEM node (N/m; zero off the patch)
  bool calibration_converged = false;         ///< both spring models' chosen calibration solves
  std::vector<Vec3> surface_points;  ///< the models' surface at rest (the FEM's first nodes)
  std::vector<Face> surface_faces;
  std::vector<ScenarioValidation> scenarios;
  nlohmann::json summary;  ///< everything above in numbers, plus the calibration and timings
};

/// @brief The surface-only counterpart of a hybrid model: its surface points, and the springs
/// among them (no skeleton, no spokes).
SpringModel surface_only_of(const SpringModel& hybrid);
/// @brief `model` without its return springs.
SpringModel without_return_springs(const SpringModel& model);

/// @brief Runs the comparison; progress goes to the log.
/// @throws InputError for an unusable model, scenario or material, or a mesh TetGen refuses
ValidationResult validate_against_fem(const SpringModel& hybrid, const SpringModel& surface_only,
                                      const ValidateOptions& options);

/// @brief scenario, fraction, model, load, displacement_mm, rms_error_mm, rms_error_rel,
/// max_error_mm, volume_change, peak_fem_mm, max_error_rel, self_intersections: one row per
/// scenario, fraction and model.
std::string validation_csv(const ValidationResult& result);
/// @brief Load against displacement of the three models in one scenario: FEM black, hybrid
/// blue, surface-only orange.
RgbImage force_displacement_plot(const ScenarioValidation& scenario);

}  // namespace medspring
