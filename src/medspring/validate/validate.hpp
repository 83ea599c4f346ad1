#pragma once
/// @file validate.hpp
/// @brief The spring models against the finite-element reference (`medspring validate`).
///
/// All three models, the hybrid, the surface-only model and the FEM, are solved to static
/// equilibrium by the same Newton solver (fem/statics.hpp) under the same loads, resolved from
/// the scenario on the model's surface points, which are also the FEM mesh's first nodes:
///   - force on a region: the spring models take it as the simulation does (by mass times the
///     region's falloff); the FEM takes the same load as a traction, piecewise linear over the
///     surface, integrated consistently over its finer boundary (the same total);
///   - a grasp: its points held at the path's largest offset (a grasp that never moves holds its
///     points in place: a fixed region); on the FEM's finer boundary, every node within the
///     grasp's region, so a finer mesh grasps the same area;
///   - a probe: a rigid sphere at the point of its path deepest from where it starts;
///   - the surroundings: the spring models' return springs (zero-length springs to each surface
///     point's rest position) stay, and the FEM stands on the same springs, as a foundation of
///     the same stiffness per unit area over its boundary; a model without them gets a fixed
///     support instead (statics needs the body held): the surface within a radius of the pole
///     opposite where the load acts.
/// Each scenario is solved at fractions of its load (continuing from the last), which gives the
/// force-displacement curves. Before comparing, both spring models are calibrated to the FEM
/// at one fraction of the global-force load: one factor over all their springs but the return
/// springs matches the FEM's push (the calibrator of tune.hpp), and, with `fit_shape`, a second
/// factor on one family relative to the rest (the hybrid's spokes, the surface-only model's
/// angular springs) is chosen, each with its push matched, to bring the surface's displacement
/// field closest to the FEM's at that load. A model's volume term takes the FEM's bulk modulus;
/// nothing else is fitted, and the other loads and scenarios are predictions.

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
  double support_radius = 0.3;  ///< of the organ's largest extent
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
};

/// @brief Models compared, in this order everywhere.
inline const std::array<const char*, 3> kValidatedModels = {"fem", "hybrid", "surface_only"};

struct ScenarioValidation {
  std::string name;
  std::string load_kind;  ///< "force", "grasp" or "probe"
  std::vector<double> fractions;
  std::vector<std::array<ModelScore, 3>> scores;  ///< per fraction, per model
  std::vector<double> peak_fem_mm;                ///< per fraction
  std::vector<Vec3> fem_displacement;             ///< per FEM node at the full load (m)
  std::array<std::vector<Vec3>, 2>
      model_displacement;  ///< hybrid, surface-only: per surface point at the full load (m)
};

struct ValidationResult {
  TetMesh fem_mesh;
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
/// max_error_mm, volume_change, peak_fem_mm: one row per scenario, fraction and model.
std::string validation_csv(const ValidationResult& result);
/// @brief Load against displacement of the three models in one scenario: FEM black, hybrid
/// blue, surface-only orange.
RgbImage force_displacement_plot(const ScenarioValidation& scenario);

}  // namespace medspring
