#include <chrono>
#include <cstdio>

#include "cli_common.hpp"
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
#include "medspring/segment/segment_volume.hpp"

namespace medspring::cli {

namespace {

// The forces and the organ model's settings, for those who tune the balloon by hand.
void add_advanced_options(CLI::App* sub, SegmentOptions& t) {
  const std::string adv = "Advanced";
  sub->add_option("--model-radius-mm", t.model_radius_mm,
                  "Neighbourhood of the seed the organ model is learned from")
      ->group(adv)
      ->capture_default_str();
  sub->add_option("--tolerance-sigma", t.tolerance_sigma,
                  "Sigmas from the organ mode that still inflate, where no valley bounds it")
      ->group(adv)
      ->capture_default_str();
  sub->add_option(
         "--refine-band-mm", t.refine_band_mm,
         "How far refinement may move the grown surface (0: 1.5 voxels; -1: no refinement)")
      ->group(adv)
      ->capture_default_str();
  sub->add_option("--pressure", t.balloon.pressure_weight, "Inflation weight")
      ->group(adv)
      ->capture_default_str();
  sub->add_option("--edge-weight", t.balloon.edge_weight, "Attraction to edges")
      ->group(adv)
      ->capture_default_str();
  sub->add_option("--tension", t.balloon.tension_weight, "Membrane smoothing")
      ->group(adv)
      ->capture_default_str();
  sub->add_option("--rigidity", t.balloon.rigidity_weight, "Thin-plate smoothing")
      ->group(adv)
      ->capture_default_str();
}

}  // namespace

Command register_segment(CLI::App& app) {
  auto job = std::make_shared<SegmentJob>();
  CLI::App* sub = app.add_subcommand(
      "segment", "Balloon segmentation: a closed, even surface mesh and mask of one organ");
  sub->add_option("--image", job->image,
                  "CT or MR volume: .nii, .nii.gz, .nrrd, .mha/.mhd, or a DICOM folder");
  add_seed_options(sub, job->seed);
  sub->add_option("--label-map", job->label_map,
                  "Fit a label map instead (e.g. TotalSegmentator output)");
  sub->add_option("--label", job->label, "Label id of the organ in --label-map");
  sub->add_option("--mask", job->mask,
                  "Fit a binary mask of the organ instead (any non-zero voxel)");
  sub->add_option("--out", job->out, "Output folder")->required();
  sub->add_option("--format", job->format, "Surface format: ply, obj, stl or vtp")
      ->check(CLI::IsMember({"ply", "obj", "stl", "vtp"}))
      ->capture_default_str();
  sub->add_flag("--ascii", job->ascii, "Write ascii PLY/STL instead of binary");
  sub->add_option("--vertices", job->vertices,
                  "Target vertex count (the paper's kidney has 458); at most edges of a quarter of "
                  "the smallest voxel");
  sub->add_option("--edge-mm", job->edge_mm,
                  "Target edge length in mm (default: the mean voxel size; at least a quarter of "
                  "the smallest voxel)");
  sub->add_option("--reference", job->reference,
                  "Reference mask (or label map with --reference-label) to score against");
  sub->add_option("--reference-label", job->reference_label,
                  "Label id in --reference (default: any non-zero voxel)");
  sub->add_option("--snapshots", job->snapshots,
                  "Iterations whose surface to save, e.g. 0,50,100,150 (at most 50)");
  sub->add_option("--max-iterations", job->max_iterations, "Iteration limit (at most 20000)")
      ->capture_default_str();
  sub->add_flag("!--no-convergence-stop", job->tuning.balloon.stop_on_convergence,
                "Run all --max-iterations iterations instead of stopping once the surface has "
                "settled (the paper's stop: e.g. --max-iterations 150)");
  sub->add_option("--smoothing-mm", job->smoothing_mm,
                  "Gaussian smoothing of the image (default: half the largest voxel size)");
  add_advanced_options(sub, job->tuning);
  return {sub, [job] {
            job->progress = show_progress();
            const nlohmann::json j = run_segment(*job);
            std::printf(
                "segment: %s, %d iterations, %d vertices, %.1f ml, edge cv %.3f, valence-6 %.2f, "
                "%s%s in %.2f s\n",
                j["status"].get<std::string>().c_str(), j["iterations"].get<int>(),
                j["vertices"].get<int>(), j["volume_ml"].get<double>(),
                j["edge_length_cv"].get<double>(), j["valence6_fraction"].get<double>(),
                j["closed"].get<bool>() && j["manifold"].get<bool>() ? "closed manifold"
                                                                     : "NOT closed/manifold",
                j["self_intersections"].get<int>() == 0 ? "" : ", SELF-INTERSECTING",
                j["seconds"].get<double>());
            if (j.contains("dice"))
              std::printf(
                  "reference: dice %.4f, mean surface distance %.2f mm, hausdorff95 %.2f mm\n",
                  j["dice"].get<double>(), j["mean_surface_distance_mm"].get<double>(),
                  j["hausdorff95_mm"].get<double>());
            std::printf("wrote %s/{%s, mask.nii.gz, segment.json}\n", job->out.c_str(),
                        j["outputs"]["surface"].get<std::string>().c_str());
          }};
}

}  // namespace medspring::cli
