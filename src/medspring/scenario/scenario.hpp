#pragma once
/// @file scenario.hpp
/// @brief Scenarios: a JSON timeline of interactions with the solver and step, so a run is
/// reproducible (schema "medspring-scenario", version 1), and the built-in presets that
/// reproduce the paper's figure 7.
///
/// {
///   "format": "medspring-scenario", "version": 1, "name": "grasp",
///   "duration_s": 3.0,
///   "solver": {"kind": "projective", "global_step": "auto", "iterations": 10, "tolerance": 0,
///              "dt_s": 0.001, "threads": 1},
///     (tolerance: the projective solver stops a step's iterations once the update is below this
///      fraction of the step's motion; iterations is then the most; 0, the default, runs them all)
///   "gravity": [0, 0, 0],                                   (m/s^2, LPS; optional)
///   "actions": [
///     {"type": "force", "region": REGION, "force_n": [fx, fy, fz], "start_s": 0, "end_s": 2,
///     "ramp_s": 0.3},
///     {"type": "grasp", "region": REGION, "start_s": 0.1, "release_s": 1.5,   (release_s optional)
///      "path": [{"t_s": 0.1, "offset_mm": [0, 0, 0]}, {"t_s": 0.6, "offset_mm": [15, 0, 0]}]},
///     {"type": "release", "at_s": 1.5, "of": 1},             (the grasp at actions[1]; default:
///     the last grasp before it)
///     {"type": "probe", "radius_mm": 5, "start_s": 0, "end_s": 2,
///      "path": [{"t_s": 0, "center_mm": [x, y, z]}, ...]}]
/// }
/// REGION, at rest positions (LPS mm):
///   {"center_mm": [x, y, z], "radius_mm": r}  surface points within r of the centre;
///   {"pole": "superior" | "inferior" | "left" | "right" | "anterior" | "posterior", "radius_mm":
///   r}
///                                              the same around the surface's extreme point that
///                                              way;
///   {"points": [i, j, ...]}                    these surface points.
/// A force spreads over its region by mass times (1 - (d/r)^2)^2, d the distance from the
/// centre, so it fades out toward the edge ("falloff": "none" spreads it evenly).
/// Times are seconds from 0; lengths millimetres; forces newtons.

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "medspring/interact/simulation.hpp"

namespace medspring {

/// @brief Surface points an action acts on.
struct Region {
  enum class Kind { Sphere, Pole, Points } kind = Kind::Sphere;
  Vec3 center_mm = Vec3::Zero();
  std::string pole;  ///< for Kind::Pole
  double radius_mm = 10;
  /// How a force's share falls off from the centre (u = d / radius): Smooth (1 - u^2)^2, peaked;
  /// Plateau 1 out to u = 1/2, then the smooth fall over the outer half (a broad load with no
  /// shear step at its edge); None 1 everywhere.
  enum class Falloff { Smooth, Plateau, None } falloff = Falloff::Smooth;
  std::vector<int> points;  ///< for Kind::Points
};

/// @brief One entry of the timeline.
struct Action {
  enum class Type { Force, Grasp, Release, Probe } type = Type::Force;
  Region region;
  Vec3 force_n = Vec3::Zero();
  double start = 0, end = 1e300, ramp = 0;  ///< s; for a grasp, end is its release
  double radius_mm = 5;                     ///< probe
  std::vector<double> path_t;               ///< s
  std::vector<Vec3> path_mm;                ///< grasp: offset; probe: centre (LPS mm)
  int of = -1;                              ///< release: the grasp it ends
};

struct Scenario {
  std::string name = "custom";
  double duration = 1;
  SimulationOptions simulation;
  std::vector<Action> actions;
};

/// @brief Reads a scenario document; `name` appears in messages.
/// @throws InputError naming the field (an unknown action, a negative time, ...)
Scenario scenario_from_json(const nlohmann::json& doc, const std::string& name);
nlohmann::json scenario_to_json(const Scenario& s);

/// @brief The presets' early stop for the projective solver (SolverOptions::tolerance): on the
/// kidney's scenarios every metric stays within 0.006 mm of the run with all 10 iterations,
/// at about two iterations a step for the hybrid (each step starts from the motion carried
/// on, SimState::acceleration). A looser stop lets one sweep end steps whose first update is
/// small while their error is not: 1e-5 left 0.15 mm through global-force's release.
constexpr double kPresetTolerance = 5e-6;

/// @brief Names of the built-in presets: global-force, grasp, release, probe.
const std::vector<std::string>& preset_names();

/// @brief A preset's name as preset_names() has it: the older "nip" and "poke" are "grasp"
/// and "probe"; any other text comes back as it is.
std::string preset_name(const std::string& name);
/// @brief A preset resolved against `model` (its poles, size and stiffness): global-force is
/// a force on the superior pole sized to push it down by about `global_fraction` of the
/// organ's height in this model (found by quasi-static trial runs); grasp holds the most
/// lateral point and pulls it out (global_fraction <= 0: left at 1 N, for the caller to size);
/// release is the grasp let go, then 2.5 s to recover; probe
/// presses a 5 mm probe into the anterior surface.
/// @throws InputError for an unknown name
Scenario make_preset(const std::string& name, const SpringModel& model,
                     double global_fraction = 1.0 / 3.0);

/// @brief `text` as a preset name (or its older name), or else a scenario file.
Scenario load_scenario(const std::string& text, const SpringModel& model);

/// @brief A pole's direction in LPS: "superior" +z, "inferior" -z, "left" +x, "right" -x,
/// "posterior" +y, "anterior" -y. @throws InputError(where, ...) for another name
Vec3 pole_direction(const std::string& pole, const std::string& where);

/// @brief The centre (rest positions, mm) of a sphere or pole `region` in `model`: the given
/// centre, or the surface's extreme point toward the pole. @throws InputError for a bad pole
Vec3 region_center_mm(const SpringModel& model, const Region& region, const std::string& where);

/// @brief The surface points of `region` in `model`, and in `falloff` each one's weight.
/// @throws InputError(where, ...) when it selects none or indexes no surface point
std::vector<int> select_region(const SpringModel& model, const Region& region,
                               const std::string& where, std::vector<double>* falloff = nullptr);

/// @brief Adds the scenario's interactions to `sim`.
/// @throws InputError for a region that selects nothing or a release of no grasp
void add_actions(Simulation& sim, const SpringModel& model, const Scenario& scenario);

}  // namespace medspring
