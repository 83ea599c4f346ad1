#include <chrono>
#include <cstdio>

#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"
#include "medspring/core/staged_output.hpp"
#include "medspring/core/version.hpp"
#include "medspring/image/mask_metrics.hpp"
#include "medspring/image/mask_ops.hpp"
#include "medspring/image/slice_render.hpp"
#include "medspring/image/volume_io.hpp"
#include "medspring/mesh/io/mesh_io.hpp"
#include "medspring/mesh/quality.hpp"
#include "medspring/mesh/self_intersection.hpp"
#include "medspring/mesh/topology.hpp"
#include "medspring/pipeline/jobs.hpp"
#include "medspring/segment/segment_volume.hpp"

namespace medspring {

namespace {

// Iterations a balloon may be given: 25 times the default, which every organ tried converges
// well within; more is a typo that would keep the machine busy for nothing.
constexpr int kMostIterations = 20000;
// Snapshots kept in one run: the paper's figure shows four.
constexpr size_t kMostSnapshots = 50;

const char* status_name(BalloonStatus s) {
  switch (s) {
    case BalloonStatus::Converged:
      return "converged";
    case BalloonStatus::MaxIterations:
      return "iteration_limit";
    case BalloonStatus::ReachedBorder:
      return "reached_border";
    case BalloonStatus::Collapsed:
      return "collapsed";
  }
  return "unknown";
}

nlohmann::json grid_json(const ImageGeometry& g) {
  nlohmann::json d = nlohmann::json::array();
  for (int r = 0; r < 3; ++r)
    d.push_back({g.direction(r, 0), g.direction(r, 1), g.direction(r, 2)});
  return {{"size", g.size},
          {"spacing_mm", to_json(g.spacing_mm)},
          {"origin_lps_mm", to_json(g.origin_mm)},
          {"direction", d}};
}

nlohmann::json model_json(const IntensityModel& m) {
  return {{"mode", m.mean}, {"sigma", m.sigma}, {"lower", m.lower}, {"upper", m.upper}};
}

Mask load_reference(const SegmentJob& job, const ImageGeometry& grid) {
  const ImageF ref = read_volume(job.reference);
  if (!ref.geometry.same_grid(grid, 1e-2))
    throw InputError(job.reference, "is on a different grid (" + ref.geometry.describe() +
                                        ") from the image (" + grid.describe() +
                                        "); expected a mask on the same grid");
  Mask m(ref.geometry, 0);
  for (size_t i = 0; i < m.data.size(); ++i)
    m.data[i] = job.reference_label >= 0 ? std::lround(ref.data[i]) == job.reference_label
                                         : ref.data[i] != 0;
  if (count_set(m) == 0)
    throw InputError(job.reference,
                     job.reference_label >= 0
                         ? "has no voxel with label " + std::to_string(job.reference_label)
                         : std::string("is empty; expected a mask of the organ"));
  return m;
}

void validate_segment(const SegmentJob& job) {
  const int inputs = !job.image.empty() + !job.label_map.empty() + !job.mask.empty();
  if (inputs != 1)
    throw InputError("--image / --label-map / --mask",
                     "give exactly one: a volume with a seed, a label map with --label, or a "
                     "binary mask");
  if (!job.label_map.empty() && job.label < 0)
    throw InputError("--label-map " + job.label_map, "needs --label N (the organ's label id)");
  if (job.label_map.empty() && job.label >= 0)
    throw InputError("--label " + std::to_string(job.label), "is for --label-map; there is none");
  if (job.image.empty() && job.seed.given())
    throw InputError("seed",
                     "is not used with --label-map or --mask; the organ's deepest voxel "
                     "is the start");
  if (job.vertices > 0 && job.edge_mm > 0)
    throw InputError("--vertices / --edge-mm", "give one resolution, not both");
  if (job.vertices < 0 || (job.vertices > 0 && job.vertices < 12))
    throw InputError("--vertices " + std::to_string(job.vertices), "expected at least 12");
  if (job.edge_mm < 0) throw InputError("--edge-mm", "expected a positive length in mm");
  if (job.smoothing_mm < 0) throw InputError("--smoothing-mm", "expected a length >= 0 in mm");
  if (job.max_iterations < 1 || job.max_iterations > kMostIterations)
    throw InputError("--max-iterations " + std::to_string(job.max_iterations),
                     "expected 1 to " + std::to_string(kMostIterations));
  if (job.out.empty()) throw InputError("--out", "missing; expected an output folder");
  mesh_format_from_path("surface." + job.format);
}

// The input as the balloon reads it: the volume, the label map, or the mask as label 1.
ImageF read_input(const SegmentJob& job) {
  if (job.mask.empty()) return read_volume(job.image.empty() ? job.label_map : job.image);
  const Mask m = read_organ_voxels(job.mask, -1);
  ImageF labels(m.geometry, 0.f);
  for (size_t i = 0; i < m.data.size(); ++i) labels.data[i] = m.data[i];
  return labels;
}

SegmentResult segment(const SegmentJob& job, const ImageF& image, std::string& seed_name) {
  const ImageGeometry& grid = image.geometry;
  if (job.edge_mm > 0 && job.edge_mm < finest_edge_mm(grid))
    throw InputError("--edge-mm " + std::to_string(job.edge_mm),
                     "is finer than the image supports; expected at least " +
                         std::to_string(finest_edge_mm(grid)) +
                         " mm (a quarter of its smallest voxel)");
  const std::vector<int> snapshots = parse_int_list(job.snapshots, "--snapshots");
  if (snapshots.size() > kMostSnapshots)
    throw InputError("--snapshots", "lists " + std::to_string(snapshots.size()) +
                                        " iterations; expected at most " +
                                        std::to_string(kMostSnapshots));
  // The advanced flags' values, with the grid-dependent defaults filled in.
  SegmentOptions so = job.tuning;
  const SegmentOptions grid_defaults = default_segment_options(grid);
  so.balloon.edge_mm = job.edge_mm > 0 ? job.edge_mm : grid_defaults.balloon.edge_mm;
  so.balloon.step_mm = grid_defaults.balloon.step_mm;
  so.output_vertices = job.vertices;
  so.balloon.max_iterations = job.max_iterations;
  so.balloon.snapshots = snapshots;
  so.balloon.progress = job.progress;
  so.smoothing_mm = job.smoothing_mm;
  if (job.image.empty()) return segment_from_label(image, job.mask.empty() ? job.label : 1, so);
  const Vec3 seed = job.seed.resolve(grid, seed_name);
  so.seed_name = seed_name;
  return segment_from_seed(image, seed, so);
}

nlohmann::json input_json(const SegmentJob& job, const SegmentResult& r, const ImageGeometry& grid,
                          const std::string& seed_name) {
  if (!job.mask.empty()) return {{"mask", job.mask}, {"grid", grid_json(grid)}};
  if (!job.label_map.empty())
    return {{"label_map", job.label_map}, {"label", job.label}, {"grid", grid_json(grid)}};
  return {{"image", job.image},
          {"grid", grid_json(grid)},
          {"seed",
           {{"given", seed_name},
            {"lps_mm", to_json(r.seed_lps)},
            {"ras_mm", to_json(lps_to_ras(r.seed_lps))},
            {"voxel", to_json(grid.lps_to_index(r.seed_lps))}}}};
}

nlohmann::json readiness_json(const SurfaceReadiness& s) {
  return {{"bounds",
           {{"closed", true},
            {"self_intersections", 0},
            {"edge_length_cv_max", s.bounds.max_edge_cv},
            {"valence6_fraction_min", s.bounds.min_valence6}}},
          {"balloon",
           {{"edge_length_cv", s.balloon_edge_cv}, {"valence6_fraction", s.balloon_valence6}}},
          {"final_remesh", s.remeshed},
          {"untangled", s.untangled},
          {"met", s.missed.empty()},
          {"missed", s.missed}};
}

// segment.json's figures of the surface: size, evenness, topology.
void add_surface_figures(nlohmann::json& j, const SegmentResult& r, const ImageGeometry& grid) {
  const MeshTopology topo = build_topology(r.surface);
  const TopologyReport topology = check_topology(r.surface);
  const MeshQuality quality = measure_quality(r.surface, topo);
  j["vertices"] = r.surface.num_vertices();
  j["faces"] = r.surface.num_faces();
  j["volume_ml"] = signed_volume(r.surface) / 1000.0;
  j["mask_volume_ml"] = count_set(r.mask) * grid.voxel_volume_ml();
  j["area_mm2"] = surface_area(r.surface);
  j["edge_length_mean_mm"] = quality.edge_mean;
  j["edge_length_cv"] = quality.edge_cv;
  j["valence6_fraction"] = quality.valence6_fraction;
  j["valence_range"] = {quality.valence_min, quality.valence_max};
  j["min_angle_deg"] = quality.min_angle_deg;
  j["closed"] = topology.closed;
  j["manifold"] = topology.manifold;
  j["oriented"] = topology.oriented;
  j["outward"] = topology.outward;
  j["genus"] = topology.genus;
  j["self_intersections"] = r.readiness.self_intersections;
  j["simulation_ready"] = readiness_json(r.readiness);
}

nlohmann::json summary_json(const SegmentJob& job, const SegmentResult& r,
                            const ImageGeometry& grid, const std::string& seed_name) {
  nlohmann::json j;
  j["medspring_version"] = MEDSPRING_VERSION;
  j["command"] = "segment";
  j["input"] = input_json(job, r, grid, seed_name);
  if (!job.image.empty()) {
    j["intensity_model"] = model_json(r.model);
    j["grow_iterations"] = r.grow_iterations;
  }
  j["start"] = {{"lps_mm", to_json(r.start_lps)}, {"radius_mm", r.start_radius_mm}};
  j["status"] = status_name(r.balloon.status);
  j["converged"] = r.balloon.status == BalloonStatus::Converged;
  j["iterations"] = r.balloon.iterations;
  add_surface_figures(j, r, grid);
  j["reverted_moves"] = r.balloon.reverted_moves;
  return j;
}

void add_reference_scores(nlohmann::json& j, const SegmentJob& job, const SegmentResult& r,
                          const Mask& reference) {
  const MaskComparison c = compare_masks(r.mask, reference);
  j["dice"] = c.dice;
  j["mean_surface_distance_mm"] = c.mean_surface_distance_mm;
  j["hausdorff95_mm"] = c.hausdorff95_mm;
  j["reference"] = {{"path", job.reference},
                    {"label", job.reference_label},
                    {"dice", c.dice},
                    {"jaccard", c.jaccard},
                    {"mean_surface_distance_mm", c.mean_surface_distance_mm},
                    {"hausdorff95_mm", c.hausdorff95_mm},
                    {"hausdorff_mm", c.hausdorff_mm},
                    {"volume_ml", c.volume_b_ml}};
}

// Everything is computed; this writes it all, or nothing.
void write_outputs(const SegmentJob& job, const SegmentResult& r, const ImageF& image,
                   const Mask& reference, nlohmann::json& j,
                   std::chrono::steady_clock::time_point start) {
  StagedOutput out(job.out);
  MeshWriteOptions wo;
  wo.binary = !job.ascii;
  const std::string input =
      !job.image.empty() ? job.image : (!job.label_map.empty() ? job.label_map : job.mask);
  wo.comment = "balloon surface of " + input;
  const std::string surface_name = "surface." + job.format;
  write_mesh(out.stage(surface_name), r.surface, wo);
  write_mask(out.stage("mask.nii.gz"), r.mask);
  nlohmann::json snaps = nlohmann::json::array();
  for (const auto& s : r.balloon.snapshots) {
    char name[64];
    std::snprintf(name, sizeof name, "snapshots/surface_iter_%04d.%s", s.iteration,
                  job.format.c_str());
    write_mesh(out.stage(name), s.mesh, wo);
    snaps.push_back(
        {{"iteration", s.iteration}, {"file", name}, {"vertices", s.mesh.num_vertices()}});
  }
  // A look at the result: three slices through the organ's centre, outline red (reference green).
  std::vector<SliceOutline> outlines;
  if (!job.reference.empty()) outlines.push_back({&reference, 0, 220, 0});
  outlines.push_back({&r.mask, 255, 40, 40});
  SliceRenderOptions so_render;
  if (job.image.empty()) {
    so_render.window_center = 0.5;
    so_render.window_width = 2.0 * std::max(1, job.label);
  }
  write_png(out.stage("preview.png"),
            render_orthogonal_slices(image, volume_centroid(r.surface), outlines, so_render));
  j["outputs"] = {{"surface", surface_name},
                  {"mask", "mask.nii.gz"},
                  {"preview", "preview.png"},
                  {"snapshots", snaps}};
  j["seconds"] = seconds_since(start);
  out.write("segment.json", j.dump(2) + "\n");
  out.commit();
}

}  // namespace

nlohmann::json run_segment(const SegmentJob& job) {
  const auto start = std::chrono::steady_clock::now();
  validate_segment(job);
  const ImageF image = read_input(job);
  Mask reference;
  if (!job.reference.empty()) reference = load_reference(job, image.geometry);
  std::string seed_name;
  const SegmentResult r = segment(job, image, seed_name);
  nlohmann::json j = summary_json(job, r, image.geometry, seed_name);
  if (!job.reference.empty()) add_reference_scores(j, job, r, reference);
  write_outputs(job, r, image, reference, j, start);
  return j;
}

}  // namespace medspring
