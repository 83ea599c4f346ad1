// Speed of the segmentation stage: whole balloon runs and the kernels inside them.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "medspring/image/phantom.hpp"
#include "medspring/image/volume_io.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/mesh/remesh.hpp"
#include "medspring/mesh/self_intersection.hpp"
#include "medspring/segment/mesh_to_mask.hpp"
#include "medspring/segment/segment_volume.hpp"

using namespace medspring;

namespace {

SegmentOptions options_for(const ImageGeometry& g) {
  SegmentOptions o = default_segment_options(g);
  o.balloon.progress = false;
  return o;
}

void BM_SegmentPhantom(benchmark::State& state) {
  const KidneyPhantom p = make_kidney_phantom();
  const SegmentOptions o = options_for(p.ct.geometry);
  for (auto _ : state) {
    const SegmentResult r = segment_from_seed(p.ct, p.center_lps, o);
    benchmark::DoNotOptimize(r.surface.vertices.data());
    state.counters["vertices"] = r.surface.num_vertices();
    state.counters["iterations"] = r.balloon.iterations;
  }
}
BENCHMARK(BM_SegmentPhantom)->Unit(benchmark::kMillisecond);

// The figure: reading the real CT, segmenting the left kidney, to a finished mask.
void BM_SegmentRealLeftKidney(benchmark::State& state) {
  const std::filesystem::path ct =
      std::filesystem::path(MEDSPRING_SHARED_DATA) / "abdomen_ct_3mm" / "ct.nii.gz";
  if (!std::filesystem::exists(ct)) {
    state.SkipWithError("shared CT not present");
    return;
  }
  for (auto _ : state) {
    const ImageF image = read_volume(ct);
    const SegmentResult r = segment_from_seed(image, ras_to_lps(Vec3(-78.1, 125.6, 357.4)),
                                              options_for(image.geometry));
    benchmark::DoNotOptimize(r.mask.data.data());
    state.counters["vertices"] = r.surface.num_vertices();
  }
}
BENCHMARK(BM_SegmentRealLeftKidney)->Unit(benchmark::kMillisecond);

void BM_SelfIntersection(benchmark::State& state) {
  const TriMesh m = make_icosphere(static_cast<int>(state.range(0)), 30.0);
  for (auto _ : state) benchmark::DoNotOptimize(find_self_intersections(m));
  state.counters["faces"] = m.num_faces();
}
BENCHMARK(BM_SelfIntersection)->Arg(3)->Arg(4)->Arg(5)->Unit(benchmark::kMicrosecond);

void BM_Remesh(benchmark::State& state) {
  TriMesh base = make_icosphere(4, 30.0);
  for (Vec3& v : base.vertices) v.x() *= 2.0;
  for (auto _ : state) {
    TriMesh m = base;
    RemeshOptions o;
    o.target_edge = 3.0;
    o.rounds = 1;
    remesh_isotropic(m, o);
    benchmark::DoNotOptimize(m.vertices.data());
  }
}
BENCHMARK(BM_Remesh)->Unit(benchmark::kMicrosecond);

void BM_MeshToMask(benchmark::State& state) {
  ImageGeometry g;
  g.size = {122, 101, 112};
  g.spacing_mm = Vec3(3, 3, 3);
  const TriMesh m = make_icosphere(5, 40.0, g.index_to_lps(Vec3(60, 50, 56)));
  for (auto _ : state) benchmark::DoNotOptimize(mesh_to_mask(m, g).data.data());
}
BENCHMARK(BM_MeshToMask)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
