#include <chrono>
#include <cstdio>
#include <sstream>

#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"
#include "medspring/core/staged_output.hpp"
#include "medspring/image/mask_ops.hpp"
#include "medspring/image/volume_io.hpp"
#include "medspring/medial/medial_io.hpp"
#include "medspring/mesh/io/vtk_polydata.hpp"
#include "medspring/pipeline/jobs.hpp"
#include "medspring/segment/mesh_to_mask.hpp"
#include "medspring/segment/segment_volume.hpp"

namespace medspring {

namespace {

// The organ's mask from a mask or label map: binary as it is, or one label of many.
Mask load_organ_mask(const std::string& path, int label) {
  const ImageF image = read_volume(path);
  const std::vector<int> ids = label_ids(image);
  for (float v : image.data)
    if (std::abs(v - std::round(v)) > 1e-3)
      throw InputError(path,
                       "holds non-integer values; expected a binary mask (0 and 1) or a label map");
  Mask m;
  if (label >= 0) {
    m = select_label(image, label);
    if (count_set(m) == 0)
      throw InputError("--label " + std::to_string(label), "is absent from " + path);
  } else {
    if (ids.size() > 1)
      throw InputError(path,
                       "is not binary: it holds " + std::to_string(ids.size()) +
                           " labels; expected a mask of one organ, or pass --label N to pick one");
    m = Mask(image.geometry, 0);
    for (size_t i = 0; i < m.data.size(); ++i) m.data[i] = image.data[i] != 0;
  }
  if (count_set(m) == 0) throw InputError(path, "is empty; expected the organ's voxels set");
  std::vector<int> comp;
  std::vector<std::size_t> sizes;
  if (label_components(m, comp, sizes) > 1) {
    logger().warn("{}: {} separate parts; keeping the largest ({} of {} voxels)", path,
                  sizes.size(), sizes[0], count_set(m));
    m = largest_component(m);
  }
  if (touches_border(m))
    logger().warn("{}: the organ touches the edge of the image; it is taken to end there", path);
  return m;
}

}  // namespace

nlohmann::json run_medial(const MedialJob& job) {
  const auto start = std::chrono::steady_clock::now();
  validate_medial_options(job.medial);
  const Mask mask = load_organ_mask(job.mask, job.label);
  // Spokes end on the organ's surface mesh: the one given, or a balloon fitted to
  // the mask (the surface the hybrid model will be built on).
  TriMesh surface;
  if (!job.surface.empty()) {
    surface = read_closed_surface(job.surface);
  } else {
    ImageF labels(mask.geometry, 0.f);
    for (size_t i = 0; i < labels.data.size(); ++i) labels.data[i] = mask.data[i];
    SegmentOptions so = default_segment_options(mask.geometry);
    so.balloon.progress = false;
    surface = segment_from_label(labels, 1, so).surface;
  }
  // Cap spokes are always made, so coverage can be reported with and without them;
  // the output keeps them only when asked.
  MedialOptions with_caps = job.medial;
  with_caps.cap_spokes = true;
  // The skeleton comes from the organ as its surface encloses it, so every atom is
  // inside the surface its spokes reach (a balloon smooths a one-voxel lip away).
  Mask enclosed = mesh_to_mask(surface, mask.geometry);
  if (count_set(enclosed) == 0)
    throw InputError(job.surface,
                     "encloses none of the mask's voxels; expected the organ's surface");
  enclosed = largest_component(enclosed);
  MedialRep rep = build_medial(enclosed, &surface, with_caps);
  const double seconds = seconds_since(start);
  const TriMesh& measured = surface;
  const MedialMetrics m = measure_medial(rep, enclosed, measured);
  if (!job.medial.cap_spokes)
    for (MedialAtom& atom : rep.atoms)
      atom.spokes.erase(std::remove_if(atom.spokes.begin(), atom.spokes.end(),
                                       [](const Spoke& s) { return s.cap; }),
                        atom.spokes.end());
  nlohmann::json metrics = {
      {"atoms", m.atoms},
      {"spokes", m.spokes - (job.medial.cap_spokes ? 0 : m.cap_spokes)},
      {"cap_spokes", job.medial.cap_spokes ? m.cap_spokes : 0},
      {"missed_spokes", m.missed_spokes},
      {"branches", rep.skeleton.branches.size()},
      {"skeleton_length_mm", rep.skeleton.total_length()},
      {"min_clearance_mm", m.min_clearance_mm},
      {"max_spoke_gap_mm", m.max_spoke_gap_mm},
      {"mean_spoke_gap_mm", m.mean_spoke_gap_mm},
      {"coverage", m.coverage_without_caps},
      {"coverage_with_cap_spokes", m.coverage},
      {"surface", job.surface.empty() ? std::string("balloon fitted to the mask") : job.surface},
      {"seconds", seconds}};
  nlohmann::json doc = medial_to_json(rep, job.medial);
  doc["source"] = {{"mask", job.mask}, {"label", job.label}, {"surface", job.surface}};
  doc["metrics"] = metrics;
  StagedOutput out(job.out);
  out.write("medial.json", doc.dump(1) + "\n");
  for (const auto& [name, data] : {std::pair{"skeleton.vtp", skeleton_polydata(rep)},
                                   std::pair{"spokes.vtp", spokes_polydata(rep)}}) {
    std::ostringstream text;
    write_polydata(text, data);
    out.write(name, text.str());
  }
  out.commit();
  return metrics;
}

}  // namespace medspring
