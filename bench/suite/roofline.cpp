#include "roofline.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <vector>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "medspring/solve/spring_kernels.hpp"

namespace medspring::bench {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

// STREAM's triad over three arrays of `bytes` in all, passes repeated for at least 20 ms a
// run; the best of `repeats` runs (GB/s, 24 bytes per element).
double triad_gbs(double bytes, int threads, int repeats) {
  const long n = std::max(1024L, static_cast<long>(bytes / 24));
  std::vector<double> a(n), b(n), c(n);
#pragma omp parallel for num_threads(threads) schedule(static)
  for (long i = 0; i < n; ++i) {
    a[i] = 0;  // first touch by the thread that streams it
    b[i] = 1.0 + i % 7;
    c[i] = 2.0 - i % 5;
  }
  double best = 0;
  const double s = 3.0;
  for (int r = 0; r < repeats; ++r) {
    long passes = 0;
    const auto t0 = Clock::now();
    do {
#pragma omp parallel for num_threads(threads) schedule(static)
      for (long i = 0; i < n; ++i) a[i] = b[i] + s * c[i];
      ++passes;
    } while (seconds_since(t0) < 0.02);
    best = std::max(best, 24.0 * n * passes / seconds_since(t0) / 1e9);
  }
  volatile double keep = a[n / 3];  // the stores are the result
  (void)keep;
  return best;
}

namespace {

#if defined(__x86_64__) && defined(__GNUC__)
// Ten independent chains of fused multiply-adds (more than the FMA units' latency times their
// count), the best of `repeats` (GFLOP/s: 2 per lane per FMA).
__attribute__((target("avx2,fma"))) double fma_gflops_avx2(int repeats) {
  const long rounds = 20'000'000;
  double best = 0;
  for (int r = 0; r < repeats; ++r) {
    __m256d acc[10];
    for (int k = 0; k < 10; ++k) acc[k] = _mm256_set1_pd(1.0 + k * 1e-3);
    const __m256d m = _mm256_set1_pd(0.999999), add = _mm256_set1_pd(1e-7);
    const auto t0 = Clock::now();
    for (long i = 0; i < rounds; ++i)
      for (int k = 0; k < 10; ++k) acc[k] = _mm256_fmadd_pd(acc[k], m, add);
    const double t = seconds_since(t0);
    __m256d sum = acc[0];
    for (int k = 1; k < 10; ++k) sum = _mm256_add_pd(sum, acc[k]);
    volatile double keep = _mm256_cvtsd_f64(sum);
    (void)keep;
    best = std::max(best, 2.0 * 4 * 10 * rounds / t / 1e9);
  }
  return best;
}

__attribute__((target("avx512f"))) double fma_gflops_avx512(int repeats) {
  const long rounds = 20'000'000;
  double best = 0;
  for (int r = 0; r < repeats; ++r) {
    __m512d acc[10];
    for (int k = 0; k < 10; ++k) acc[k] = _mm512_set1_pd(1.0 + k * 1e-3);
    const __m512d m = _mm512_set1_pd(0.999999), add = _mm512_set1_pd(1e-7);
    const auto t0 = Clock::now();
    for (long i = 0; i < rounds; ++i)
      for (int k = 0; k < 10; ++k) acc[k] = _mm512_fmadd_pd(acc[k], m, add);
    const double t = seconds_since(t0);
    __m512d sum = acc[0];
    for (int k = 1; k < 10; ++k) sum = _mm512_add_pd(sum, acc[k]);
    alignas(64) double lanes[8];
    _mm512_store_pd(lanes, sum);
    volatile double keep = lanes[0];
    (void)keep;
    best = std::max(best, 2.0 * 8 * 10 * rounds / t / 1e9);
  }
  return best;
}
#endif

// One plain spring of `size` points in plain_residuals4 (spring_kernels.cpp): its stencil
// d = b + sum w z, |d|^2, 1/|d| by an estimate and two Newton steps, g = (k L/|d| - kc) d.
double spring_flops(const SpringBlock& b) {
  double stencil = b.unit_weights ? (b.size == 2   ? 3
                                     : b.size == 3 ? 9
                                                   : 0)  // z0 - (z1 + z2)/2
                                  : 3.0 * b.size + 3.0 * (b.size - 1);
  if (b.has_offsets) stencil += 3;
  const double length2 = 5, inverse_sqrt = 9, scale = 2, term = 3;
  return stencil + length2 + inverse_sqrt + scale + term;
}

// Its loads and stores: point offsets (4 bytes each), weights unless unit, offsets, k L and
// k + c/dt, the points' positions (32 bytes each, 4 per point), its term (32 bytes).
double spring_bytes_touched(const SpringBlock& b) {
  return 4.0 * b.size + (b.unit_weights ? 0 : 8.0 * b.size) + (b.has_offsets ? 24 : 0) + 16 +
         32.0 * b.size + 32;
}

// The same arrays once each: the positions are the sweep's own (counted per point), and the
// term is written here and read back by the gather.
double spring_bytes_streamed(const SpringBlock& b) {
  return 4.0 * b.size + (b.unit_weights ? 0 : 8.0 * b.size) + (b.has_offsets ? 24 : 0) + 16 + 32 +
         32;
}

// Per incidence in gather_row4: its spring's byte offset and weight, the term (32 bytes), one
// FMA on three coordinates. Per point in chebyshev_rows: z, prev, base (32 bytes each), two
// coefficients, the incidence range, the store of next; 32 operations (the Jacobi update,
// Chebyshev's extrapolation, the move's square).
constexpr double kIncidenceFlops = 6, kIncidenceBytesTouched = 44, kIncidenceBytesStreamed = 12;
constexpr double kPointFlops = 32, kPointBytes = 32 * 3 + 16 + 4 + 32;

}  // namespace

MachineLimits measure_machine(int repeats) {
  MachineLimits m;
  m.bandwidth_gbs_1 = triad_gbs(kBeyondCaches, 1, repeats);
  m.bandwidth_gbs_2 = triad_gbs(kBeyondCaches, 2, repeats);
#if defined(__x86_64__) && defined(__GNUC__)
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"))
    m.fma_gflops_avx2 = fma_gflops_avx2(repeats);
  if (__builtin_cpu_supports("avx512f")) m.fma_gflops_avx512 = fma_gflops_avx512(repeats);
#endif
  return m;
}

IterationCost chebyshev_iteration_cost(const SpringModel& model) {
  const SpringKernels kernels(model, true);
  IterationCost c;
  c.points = model.num_points();
  for (const SpringBlock& b : kernels.blocks()) {
    const long n = b.count();
    c.springs += n;
    c.incidences += n * b.size;
    c.flops += n * spring_flops(b);
    c.bytes_touched += n * spring_bytes_touched(b);
    c.bytes_streamed += n * spring_bytes_streamed(b);
  }
  c.flops += c.incidences * kIncidenceFlops + c.points * kPointFlops;
  c.bytes_touched += c.incidences * kIncidenceBytesTouched + c.points * kPointBytes;
  c.bytes_streamed += c.incidences * kIncidenceBytesStreamed + c.points * kPointBytes;
  return c;
}

RooflineRow roofline_row(int vertices, const IterationCost& cost, double seconds_per_iteration,
                         const MachineLimits& limits, int repeats) {
  RooflineRow r;
  r.vertices = vertices;
  r.cost = cost;
  r.seconds_per_iteration = seconds_per_iteration;
  r.gflops = cost.flops / seconds_per_iteration / 1e9;
  r.gbs_streamed = cost.bytes_streamed / seconds_per_iteration / 1e9;
  r.intensity = cost.flops / cost.bytes_streamed;
  const double peak = std::max(limits.fma_gflops_avx2, limits.fma_gflops_avx512);
  r.bandwidth_gbs = triad_gbs(cost.bytes_streamed, 1, repeats);
  const double memory = r.intensity * r.bandwidth_gbs;
  r.bound = memory < peak ? "memory" : "compute";
  r.bound_gflops = std::min(memory, peak);
  return r;
}

}  // namespace medspring::bench
