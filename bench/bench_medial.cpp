// Speed of the medial stage on the real left kidney mask: skeleton, 24 atoms, 18 spokes each,
// cast to a balloon surface fitted beforehand (outside the timing).
#include <benchmark/benchmark.h>

#include <filesystem>

#include "medspring/image/volume_io.hpp"
#include "medspring/medial/medial_rep.hpp"
#include "medspring/segment/segment_volume.hpp"

using namespace medspring;

namespace {

void BM_MedialRealLeftKidney(benchmark::State& state) {
  const std::filesystem::path path =
      std::filesystem::path(MEDSPRING_SHARED_DATA) / "abdomen_ct_3mm" / "kidney_left_mask.nii.gz";
  if (!std::filesystem::exists(path)) {
    state.SkipWithError("shared data not present");
    return;
  }
  const ImageF labels = read_volume(path);
  Mask mask(labels.geometry, 0);
  for (size_t i = 0; i < mask.data.size(); ++i) mask.data[i] = labels.data[i] > 0.5f;
  SegmentOptions so = default_segment_options(labels.geometry);
  so.balloon.progress = false;
  const TriMesh surface = segment_from_label(labels, 1, so).surface;
  for (auto _ : state) {
    const MedialRep rep = build_medial(mask, &surface, MedialOptions{});
    benchmark::DoNotOptimize(rep.atoms.data());
    state.counters["branches"] = static_cast<double>(rep.skeleton.branches.size());
  }
}
BENCHMARK(BM_MedialRealLeftKidney)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
