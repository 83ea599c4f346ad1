#include <cmath>
#include <cstdio>
#include <filesystem>

#include "cli_common.hpp"
#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"
#include "medspring/core/staged_output.hpp"
#include "medspring/model/model_io.hpp"
#include "medspring/scenario/run.hpp"

namespace fs = std::filesystem;

namespace medspring::cli {

Command register_pipeline(CLI::App& app) {
  auto job = std::make_shared<PipelineJob>();
  CLI::App* sub = app.add_subcommand("pipeline",
                                     "Segment, medial, build (hybrid and surface-only), tune and "
                                     "simulate in one go, with a report and figures");
  sub->add_option("--image", job->segment.image,
                  "CT volume (with a seed): .nii, .nii.gz, .nrrd, .mha, or a DICOM folder");
  add_seed_options(sub, job->segment.seed);
  sub->add_option("--label-map", job->segment.label_map,
                  "Or a label map (TotalSegmentator, 3D Slicer) with --label");
  sub->add_option("--label", job->segment.label, "Label id of the organ in --label-map");
  sub->add_option("--mask", job->segment.mask,
                  "Or a binary mask of the organ (any non-zero voxel)");
  sub->add_option("--reference", job->segment.reference,
                  "Reference mask or label map to score the segmentation against");
  sub->add_option("--reference-label", job->segment.reference_label, "Label id in the reference");
  sub->add_option("--vertices", job->vertices,
                  "Surface vertices (the paper's kidney: 458); at most edges of a quarter of the "
                  "smallest voxel")
      ->capture_default_str();
  sub->add_option("--ties-per-point", job->ties_per_point,
                  "Atoms each surface point is tied to, 0 to 24 (default 2, 0 with --paper; "
                  "more: closer to a finite-element solid, slower steps; docs/validation.md)");
  sub->add_flag("--paper", job->paper,
                "The paper's own models (as `build --paper`), tuned by the paper's scaling (c, m "
                "and k together, as `tune --scaling paper`)");
  sub->add_option("--scenarios", job->scenarios, "Presets or scenario files to run on both models")
      ->delimiter(',')
      ->capture_default_str();
  sub->add_option("--frame-every", job->frame_every,
                  "Steps between frames (default: about 30 per simulated second; -1: none; at "
                  "most 1000 frames a run)");
  sub->add_flag("--no-figures{false}", job->figures, "Draw no figures (the numbers only)");
  sub->add_flag("--no-tune{false}", job->tune, "Keep the default parameters (no tuning)");
  sub->add_option("--tune-force-n", job->tune_force_n, "Tuning load into the anterior pole (N)")
      ->capture_default_str();
  sub->add_option("--tune-mm", job->tune_mm,
                  "Settled depth the tuning load should reach (mm, +-5%)")
      ->capture_default_str();
  sub->add_option("--out", job->out, "Output folder (a run that fails leaves it as it was)")
      ->required();
  return {sub, [job] {
            job->progress = show_progress();
            const nlohmann::json s = run_pipeline(*job);
            std::printf("pipeline: report at %s\n",
                        (fs::path(job->out) / "report.md").string().c_str());
            for (const auto& [name, runs] : s["scenarios"].items())
              std::printf(
                  "  %-13s lowest volume ratio: hybrid %.3f, surface-only %.3f; inverted "
                  "triangles: %d vs %d\n",
                  name.c_str(), runs["hybrid"]["min_volume_ratio"].get<double>(),
                  runs["surface_only"]["min_volume_ratio"].get<double>(),
                  runs["hybrid"]["max_inverted_triangles"].get<int>(),
                  runs["surface_only"]["max_inverted_triangles"].get<int>());
          }};
}

}  // namespace medspring::cli
