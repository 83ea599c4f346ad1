#pragma once
/// @file roofline.hpp
/// @brief How far the fast solver is from this machine's limits: the machine's memory
/// bandwidth and floating-point peak, measured, and one Chebyshev iteration's bytes and
/// floating-point operations, counted from the kernels (this VM has no hardware counters).

#include <string>
#include <vector>

#include "medspring/model/spring_model.hpp"

namespace medspring::bench {

/// @brief This machine's limits, measured.
struct MachineLimits {
  double bandwidth_gbs_1 = 0;    ///< STREAM triad a = b + s c on arrays far beyond the caches,
                                 ///< one thread (GB/s, 24 bytes per element as STREAM counts)
  double bandwidth_gbs_2 = 0;    ///< the same on two threads
  double fma_gflops_avx2 = 0;    ///< double-precision FMA throughput of one core, 4 lanes
  double fma_gflops_avx512 = 0;  ///< the same with 8 lanes (0 where the CPU has no AVX-512)
};

/// @brief Measures the limits: the best of `repeats` runs of each.
MachineLimits measure_machine(int repeats = 5);

/// Three arrays of 64 MiB each: beyond every cache of this machine.
constexpr double kBeyondCaches = 3 * 64.0 * (1 << 20);

/// @brief STREAM's triad a = b + s c over three arrays of `bytes` in all, on `threads` threads:
/// the bandwidth a working set of that size gets from wherever it lives (a cache or memory),
/// GB/s with 24 bytes per element as STREAM counts, the best of `repeats` runs.
double triad_gbs(double bytes, int threads, int repeats = 5);

/// @brief One Chebyshev sweep iteration of a model (SpringKernels' blocks, the projective
/// solver's per-point sweep), counted from the kernels' loads, stores and arithmetic.
struct IterationCost {
  long springs = 0;     ///< the springs the iteration projects (return springs are per point)
  long incidences = 0;  ///< spring-point incidences the sweep gathers
  long points = 0;
  double flops = 0;           ///< double-precision operations on the three coordinates (a 4-lane
                              ///< operation's unused fourth lane not counted)
  double bytes_touched = 0;   ///< bytes the kernels load and store (every gather counted)
  double bytes_streamed = 0;  ///< each array read or written once: the traffic from memory
                              ///< where nothing stays in the caches between the passes
};

/// @brief The cost of one iteration on `model` (its surface and any plain springs; clustered
/// springs are counted as plain ones, so a hybrid's figure is a lower bound).
IterationCost chebyshev_iteration_cost(const SpringModel& model);

/// @brief One size's place against the limits.
struct RooflineRow {
  int vertices = 0;
  IterationCost cost;
  double seconds_per_iteration = 0;  ///< measured: a step's time over its iterations
  double gflops = 0, gbs_streamed = 0;
  double bandwidth_gbs = 0;  ///< the triad's over a working set of the streamed bytes
  double intensity = 0;      ///< flops per streamed byte
  double bound_gflops = 0;   ///< min(peak, intensity x bandwidth)
  /// "memory" where intensity x the working set's bandwidth is below the FMA peak (whichever
  /// level of the memory it lives in), else "compute"
  std::string bound;
};

/// @brief Places a measured time per iteration on the roofline (one thread): the FMA peak of
/// `limits`, and the triad's bandwidth over the iteration's working set, measured here.
RooflineRow roofline_row(int vertices, const IterationCost& cost, double seconds_per_iteration,
                         const MachineLimits& limits, int repeats = 5);

}  // namespace medspring::bench
