#pragma once
/// @file run.hpp
/// @brief Runs a scenario on a model and writes what happened: a ParaView time series, the
/// metrics over time, and a summary.
///
/// Outputs in the folder (all appear whole or not at all):
///   frames.pvd + frames/frame_NNNNN.vtp  the surface triangles (and the interior springs as
///                                       lines) every `frame_every` steps, displacement as point
///                                       data
///   metrics.csv    time_s, volume_ml, volume_ratio, max_disp_mm, rms_disp_mm, inverted_triangles,
///                  self_intersections, kinetic_energy_j, tool_force_n, tool_fx_n, tool_fy_n,
///                  tool_fz_n
///   summary.json   the model and solver, the extremes of each metric, the time to return to
///                  rest after the last release, steps per second
///   scenario.json  the scenario as run (a preset resolved against this model), to rerun or to
///                  run on another model
///   checkpoint.json  with checkpoints on: the whole state at the last checkpoint (see below)
///
/// Checkpoints (RunOptions::checkpoint_every, resume, stop_at). Every so many simulated seconds
/// and at the end, the run commits what it has written so far (the frames, and metrics.csv,
/// frames.pvd and scenario.json up to then) and then replaces checkpoint.json, atomically: a
/// JSON document {"format": "medspring-checkpoint", "version": 1, "model": {"file", "file_hash",
/// "fingerprint"}, "scenario": ..., "run": {steps, frame_every, ...}, "step", "time_s",
/// "simulation": Simulation::save_state(), "runner": {the metrics rows and frame list so far,
/// the extremes kept for summary.json, ...}, "checksum"}, every double in it exact (a hex
/// float, or an array's raw little-endian bytes in base64). A run resumed from it continues
/// from that step into the output folder (the frames before it must be there, or beside the
/// checkpoint) and ends with the very same files as the run never interrupted: the same
/// positions and velocities bit for bit, the same metrics rows, frames and summary values
/// (but for the timings, steps_per_second and wall_seconds, which add up over the parts).

#include <nlohmann/json.hpp>
#include <string>

#include "medspring/scenario/scenario.hpp"

namespace medspring {

struct RunOptions {
  int frame_every = 0;  ///< steps between frames; 0: about 30 per simulated second; < 0: no frames
  int metrics_every = 0;  ///< steps between metrics rows; 0: every 10 ms of simulated time
  bool progress = true;
  double rest_tolerance_mm = 0.5;  ///< "back at rest": RMS displacement below this
  double checkpoint_every =
      0;               ///< > 0: a checkpoint every this many simulated seconds (and one at the end)
  std::string resume;  ///< a checkpoint.json to continue from (into out_dir)
  double stop_at =
      0;  ///< > 0: end at the first step at or past this time (s), after a checkpoint there
  std::string model_file;  ///< the model's file, whose path and hash checkpoints keep (empty: none)
};

/// @brief Shape measures of the surface at one state.
struct ShapeMetrics {
  double volume_ml = 0, volume_ratio = 1, max_disp_mm = 0, rms_disp_mm = 0;
  int inverted_triangles = 0;  ///< normal turned more than 90 degrees from its rest direction
  int self_intersections = 0;  ///< pairs of surface triangles crossing
};

/// @brief Measures the surface of a model against its rest shape (whose volume and normals it
/// computes once, for the many states of a run).
class ShapeMeter {
 public:
  explicit ShapeMeter(const SpringModel& model);  ///< `model` must outlive the meter
  ShapeMetrics operator()(const Eigen::VectorXd& x) const;

 private:
  const SpringModel& m_model;
  double m_rest_volume_ml = 0;
  std::vector<Vec3> m_rest_normals;
};

/// @brief Measures the surface of `model` at positions `x` against its rest shape, once.
ShapeMetrics measure_shape(const SpringModel& model, const Eigen::VectorXd& x);

/// @brief Runs `scenario` on `model` and writes the outputs into `out_dir`.
/// @return the summary (also written to summary.json)
/// @throws InputError for a scenario that does not fit the model; SimulationError when the
///         step cannot be made stable (nothing is written then)
/// @return the summary (also written to summary.json); when it stops at options.stop_at,
///         {"stopped_at_s", "step", "checkpoint"} instead
/// @throws InputError for a scenario that does not fit the model, or a checkpoint to resume
///         that is missing, corrupt, of another version, or of another model, scenario or
///         run settings (naming the file and what it expected; nothing is written then);
///         SimulationError when the step cannot be made stable (nothing is written then but
///         what earlier checkpoints committed)
nlohmann::json run_scenario(const SpringModel& model, const Scenario& scenario,
                            const std::string& out_dir, const RunOptions& options = {});

/// @brief Reads a checkpoint and checks its format, version and checksum.
/// @throws InputError naming `path` when it is missing, not a checkpoint, of another version,
///         truncated or corrupt
nlohmann::json read_checkpoint(const std::string& path);

/// @brief A hash of everything in `model` that its motion depends on (points, masses, springs,
/// dampers, surface), as exact::hash_text().
std::string model_fingerprint(const SpringModel& model);

}  // namespace medspring
