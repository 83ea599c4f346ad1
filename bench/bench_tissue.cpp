// Tissue's cost per step from C++, with the positions read out each step (mm, into the
// caller's buffer): the figure Python's cost per step is set against
// (scripts/python_step_cost.py). The model comes from MEDSPRING_BENCH_MODEL (a model.json),
// or else is the 642-vertex icosphere.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <vector>

#include "medspring/api/tissue.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/model/model_io.hpp"
#include "medspring/model/surface_model.hpp"

namespace {

medspring::Tissue make_tissue() {
  const char* path = std::getenv("MEDSPRING_BENCH_MODEL");
  if (path && *path) return medspring::Tissue::load(path);
  return medspring::Tissue(medspring::build_surface_model(medspring::make_icosphere(3, 30.0)));
}

void BM_StepAndPositions(benchmark::State& state) {
  medspring::Tissue tissue = make_tissue();
  std::vector<double> xyz(3 * static_cast<size_t>(tissue.points()));
  tissue.step(200);  // past the start-up's first factorisations
  for (auto _ : state) {
    tissue.step();
    tissue.positions_mm(xyz.data(), xyz.size());
    benchmark::DoNotOptimize(xyz.data());
  }
}
BENCHMARK(BM_StepAndPositions)->Unit(benchmark::kMicrosecond)->MinTime(1.0);

}  // namespace

BENCHMARK_MAIN();
