#pragma once
/// @file realtime_bench.hpp
/// @brief The real-time loop's benchmark (`medspring loop-bench`): a model stepped on the wall
/// clock at a fixed rate while a scripted device grasps its anterior pole, pulls it out and
/// lets go, again and again, and a render thread reads its positions at 60 Hz. Each tick's
/// lateness (its step's end against its deadline) gives the figures.

#include <vector>

#include "medspring/realtime/realtime_loop.hpp"

namespace medspring::bench {

/// @brief Settings of run_loop_bench().
struct LoopBenchOptions {
  double rate_hz = 1000;  ///< ticks per second; the step is 1 / rate_hz (the simulation keeps time)
  double seconds = 10;    ///< wall time to run
  double render_hz = 60;  ///< the render thread's reads of the positions
  double spin_s = 0;      ///< spin this long before each tick instead of sleeping (WallClock)
  int threads = 1;        ///< the solver's threads
  int priority = 0;       ///< the loop thread's SCHED_FIFO priority (0: an ordinary thread)
  double tolerance = 5e-6;  ///< the projective solver's early stop (the presets')
};

/// @brief What a run measured.
struct LoopBenchResult {
  LatenessReport lateness;        ///< over every tick
  double rate_hz = 0;             ///< ticks per wall second achieved
  double step_us = 0;             ///< the loop's mean time per tick's step (last half second)
  long ticks = 0, frames = 0;     ///< ticks stepped; frames the render thread read
  double max_device_force_n = 0;  ///< the largest force rendered on the device
  int grasps = 0;                 ///< times the jaws closed on tissue
};

/// @brief Runs the benchmark on `model` (its surface's most anterior point is grasped).
LoopBenchResult run_loop_bench(const SpringModel& model, const LoopBenchOptions& options);

/// @brief The highest of `rates` (Hz, ascending) whose run of `seconds` keeps its p99 lateness
/// within 10% of its period, and every run's result; 0 when none does.
double highest_rate(const SpringModel& model, const LoopBenchOptions& options,
                    const std::vector<double>& rates,
                    std::vector<LoopBenchResult>* results = nullptr);

}  // namespace medspring::bench
