#pragma once
/// @file soak.hpp
/// @brief A long run of random interactions (forces, grasps, probe presses), each followed by a
/// release and a settle, that checks what a trainer left running overnight needs: the state
/// stays finite, the tissue goes back to its rest shape every time (no drift), and memory
/// stays flat.

#include <cstdint>
#include <functional>
#include <vector>

#include "medspring/interact/simulation.hpp"

namespace medspring {

/// @brief Settings of a soak run.
struct SoakOptions {
  SimulationOptions simulation;  ///< solver and step
  long steps = 1000000;          ///< steps in all
  std::uint64_t seed = 1;        ///< the interactions' random sequence
  double active_s = 0.3;         ///< how long each interaction acts
  double settle_s = 2.0;         ///< how long the tissue then rests before it is measured
  double max_force_n = 2.0;      ///< region forces and probe depths scale up to this
};

/// @brief One interaction and how the tissue came back from it.
struct SoakEpisode {
  long end_step = 0;
  const char* kind = "";            ///< "force", "grasp" or "probe"
  double peak_displacement_mm = 0;  ///< largest point displacement from rest while it acted
  double settled_rms_mm = 0;        ///< RMS distance from rest at the end of the settle
  double rss_mb = 0;                ///< resident memory then
};

/// @brief What a soak run saw.
struct SoakReport {
  std::vector<SoakEpisode> episodes;
  long steps = 0;
  bool finite = true;             ///< no NaN or infinity in any state
  int recovered_steps = 0;        ///< steps the guard had to redo
  double max_settled_rms_mm = 0;  ///< the worst return to rest
  double rss_first_mb = 0, rss_last_mb = 0, peak_rss_mb = 0;
  double wall_seconds = 0;
};

/// @brief Runs `options.steps` steps of random interactions on `model`; `progress(done)` is
/// called every few thousand steps.
/// @throws SimulationError if the guard cannot save a step
SoakReport run_soak(const SpringModel& model, const SoakOptions& options,
                    const std::function<void(long, const SoakEpisode*)>& progress = {});

/// @brief Resident and peak resident memory of this process (MB), from /proc/self/status;
/// zeros where it cannot be read.
std::pair<double, double> process_memory_mb();

}  // namespace medspring
