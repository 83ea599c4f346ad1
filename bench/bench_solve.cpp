// Microseconds per step of the three solvers (the projective one with each global step) and of
// Bullet's soft body on the same icosphere surfaces (642 to 40962 vertices), dt = 1 ms,
// 10 iterations, in one run.
// `medspring bench` runs the same suite with its own timer and prints JSON.
#include <benchmark/benchmark.h>

#include "solver_bench.hpp"

using namespace medspring;
using namespace medspring::bench;

namespace {

void run(benchmark::State& state, BenchCase c) {
  const auto stepper = make_stepper(c);
  for (int k = 0; k < 20; ++k) stepper->step();
  for (auto _ : state) stepper->step();
  state.counters["vertices"] = stepper->vertices();
  state.counters["springs"] = stepper->springs();
  state.counters["substeps"] = stepper->substeps();
  state.counters["steps_per_second"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

const int kRegistered = [] {
  for (const BenchCase& c : default_cases({3, 4, 5, 6}, {1, 2})) {
    const std::string name = c.engine == "bullet"
                                 ? "bullet/" + std::to_string(10 * (1 << (2 * c.level)) + 2)
                                 : case_solver_name(c) + "/" +
                                       std::to_string(10 * (1 << (2 * c.level)) + 2) +
                                       "/threads:" + std::to_string(c.threads);
    benchmark::RegisterBenchmark(name.c_str(), run, c)->Unit(benchmark::kMicrosecond)->MinTime(0.5);
  }
  return 0;
}();

}  // namespace

BENCHMARK_MAIN();
