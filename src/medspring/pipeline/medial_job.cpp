#include <algorithm>
#include <chrono>
#include <sstream>

#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"
#include "medspring/core/staged_output.hpp"
#include "medspring/image/mask_ops.hpp"
#include "medspring/medial/medial_io.hpp"
#include "medspring/mesh/io/vtk_polydata.hpp"
#include "medspring/pipeline/jobs.hpp"
#include "medspring/segment/mesh_to_mask.hpp"
#include "medspring/segment/segment_volume.hpp"

namespace medspring {

namespace {

// The organ's mask from a mask or label map: binary as it is, or one label of many; its
// largest part when it has several.
Mask load_organ_mask(const std::string& path, int label) {
  Mask m = read_organ_voxels(path, label);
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

// The surface the hybrid model will be built on, when only a mask is given: a balloon fitted
// to it with segment's defaults.
TriMesh balloon_for(const Mask& mask) {
  ImageF labels(mask.geometry, 0.f);
  for (size_t i = 0; i < labels.data.size(); ++i) labels.data[i] = mask.data[i];
  SegmentOptions so = default_segment_options(mask.geometry);
  so.balloon.progress = false;
  return segment_from_label(labels, 1, so).surface;
}

void drop_cap_spokes(MedialRep& rep) {
  for (MedialAtom& atom : rep.atoms)
    atom.spokes.erase(std::remove_if(atom.spokes.begin(), atom.spokes.end(),
                                     [](const Spoke& s) { return s.cap; }),
                      atom.spokes.end());
}

nlohmann::json metrics_json(const MedialRep& rep, const MedialMetrics& m, bool caps_kept) {
  return {{"atoms", m.atoms},
          {"spokes", m.spokes - (caps_kept ? 0 : m.cap_spokes)},
          {"cap_spokes", caps_kept ? m.cap_spokes : 0},
          {"missed_spokes", m.missed_spokes},
          {"branches", rep.skeleton.branches.size()},
          {"skeleton_length_mm", rep.skeleton.total_length()},
          {"skeleton_grid_mm", rep.report.grid_mm},
          {"min_clearance_mm", m.min_clearance_mm},
          {"max_spoke_gap_mm", m.max_spoke_gap_mm},
          {"mean_spoke_gap_mm", m.mean_spoke_gap_mm},
          {"coverage", m.coverage_without_caps},
          {"coverage_with_cap_spokes", m.coverage}};
}

// Atoms and spokes from the organ as `surface` encloses it on `grid`, so every atom is inside
// the surface its spokes reach (a balloon smooths a one-voxel lip away).
MedialResult medial_on_grid(const TriMesh& surface, const ImageGeometry& grid,
                            const MedialOptions& options, const std::string& surface_name) {
  Mask enclosed = mesh_to_mask(surface, grid);
  if (count_set(enclosed) == 0)
    throw InputError(surface_name, "encloses no voxel; expected the organ's surface");
  enclosed = largest_component(enclosed);
  // Cap spokes are always made, so coverage can be reported with and without them; the output
  // keeps them only when asked.
  MedialOptions with_caps = options;
  with_caps.cap_spokes = true;
  MedialResult r;
  r.rep = build_medial(enclosed, &surface, with_caps);
  const MedialMetrics m = measure_medial(r.rep, enclosed, surface);
  if (!options.cap_spokes) drop_cap_spokes(r.rep);
  r.metrics = metrics_json(r.rep, m, options.cap_spokes);
  return r;
}

// With a surface, the skeleton of what it encloses on the mask's grid. Without one, a balloon
// fitted to the mask is the surface, and the medial representation is that surface's, as
// `medial --surface` makes it from the balloon's file: the mask alone or its balloon's surface
// alone give the same atoms.
MedialResult medial_from_mask(const MedialJob& job) {
  const Mask mask = load_organ_mask(job.mask, job.label);
  if (job.surface.empty()) {
    MedialResult r = medial_from_surface(balloon_for(mask), job.medial, job.mask);
    r.metrics["surface"] = "balloon fitted to the mask";
    return r;
  }
  const TriMesh surface = read_closed_surface(job.surface, job.repair);
  MedialResult r = medial_on_grid(surface, mask.geometry, job.medial, job.surface);
  r.metrics["surface"] = job.surface;
  return r;
}

void write_medial(const MedialJob& job, const MedialResult& r) {
  nlohmann::json doc = medial_to_json(r.rep, job.medial);
  doc["source"] = {{"mask", job.mask}, {"label", job.label}, {"surface", job.surface}};
  doc["metrics"] = r.metrics;
  StagedOutput out(job.out);
  out.write("medial.json", doc.dump(1) + "\n");
  for (const auto& [name, data] : {std::pair{"skeleton.vtp", skeleton_polydata(r.rep)},
                                   std::pair{"spokes.vtp", spokes_polydata(r.rep)}}) {
    std::ostringstream text;
    write_polydata(text, data);
    out.write(name, text.str());
  }
  out.commit();
}

}  // namespace

MedialResult medial_from_surface(const TriMesh& surface, const MedialOptions& options,
                                 const std::string& name) {
  validate_medial_options(options);
  const double voxel = surface_voxel_mm(surface);
  const Mask grid = voxelise_surface(surface, voxel);
  MedialResult r = medial_on_grid(surface, grid.geometry, options, name);
  r.metrics["surface"] = name;
  r.metrics["voxel_mm"] = voxel;
  logger().info("{}: voxelised at {:.2f} mm for its skeleton", name, voxel);
  return r;
}

nlohmann::json run_medial(const MedialJob& job) {
  const auto start = std::chrono::steady_clock::now();
  validate_medial_options(job.medial);
  if (job.mask.empty() && job.surface.empty())
    throw InputError("--mask / --surface",
                     "missing; give the organ's mask (or a label map with --label), its closed "
                     "surface mesh, or both");
  if (job.out.empty()) throw InputError("--out", "missing; expected an output folder");
  if (job.mask.empty() && job.label >= 0)
    throw InputError("--label " + std::to_string(job.label),
                     "picks a label of --mask's label map; there is no --mask");
  MedialResult r = job.mask.empty()
                       ? medial_from_surface(read_closed_surface(job.surface, job.repair),
                                             job.medial, job.surface)
                       : medial_from_mask(job);
  r.metrics["seconds"] = seconds_since(start);
  write_medial(job, r);
  return r.metrics;
}

}  // namespace medspring
