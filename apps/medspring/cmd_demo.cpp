#include <cstdio>
#include <filesystem>
#include <fstream>

#include "cli_common.hpp"
#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"
#include "medspring/core/staged_output.hpp"
#include "medspring/image/mask_ops.hpp"
#include "medspring/image/phantom.hpp"
#include "medspring/image/volume_io.hpp"

namespace fs = std::filesystem;

namespace medspring::cli {

Command register_demo(CLI::App& app) {
  auto out = std::make_shared<std::string>("medspring-demo");
  CLI::App* sub = app.add_subcommand(
      "demo", "The whole pipeline on the generated kidney phantom, with a short report");
  sub->add_option("--out", *out, "Output folder")->capture_default_str();
  return {sub, [out] {
            const fs::path dir(*out);
            // The phantom is the demo's input: generate it first.
            const KidneyPhantom p = make_kidney_phantom();
            {
              StagedOutput stage(dir / "phantom");
              write_volume(stage.stage("ct.nii.gz"), p.ct);
              write_mask(stage.stage("truth_mask.nii.gz"), p.truth);
              stage.commit();
            }
            logger().info("demo: phantom written to {}", (dir / "phantom").string());
            PipelineJob job;
            job.segment.image = (dir / "phantom" / "ct.nii.gz").string();
            const Vec3 ras = lps_to_ras(p.center_lps);
            job.segment.seed.ras = std::to_string(ras.x()) + "," + std::to_string(ras.y()) + "," +
                                   std::to_string(ras.z());
            job.segment.reference = (dir / "phantom" / "truth_mask.nii.gz").string();
            job.segment.snapshots = "0,50,100,150";
            job.out = dir.string();
            job.progress = show_progress();
            const nlohmann::json s = run_pipeline(job);

            std::string md = "# medspring demo report\n\n";
            md += "Input: a generated kidney phantom (`phantom/ct.nii.gz`, " +
                  std::to_string(p.ct.geometry.size[0]) + "x" +
                  std::to_string(p.ct.geometry.size[1]) + "x" +
                  std::to_string(p.ct.geometry.size[2]) +
                  " voxels) with its exact mask (`phantom/truth_mask.nii.gz`), run through the "
                  "whole pipeline: balloon "
                  "segmentation, medial atoms and spokes, the hybrid and the surface-only models, "
                  "and the paper's "
                  "scenarios on both.\n\n";
            md += pipeline_markdown(s);
            md +=
                "\nSnapshots of the balloon at iterations 0, 50, 100, 150 are in "
                "`segment/snapshots/`. Open "
                "`segment/surface.ply`, `medial/spokes.vtp` and `phantom/ct.nii.gz` together in 3D "
                "Slicer or ParaView (all LPS "
                "millimetres), and `simulate/*/*/frames.pvd` in ParaView to play a scenario.\n";
            write_file_atomic(dir / "report.md", md);
            std::printf(
                "demo: dice %.4f against the phantom's exact mask; global force: lowest volume "
                "ratio hybrid %.3f, "
                "surface-only %.3f; report at %s\n",
                s["segment"]["dice"].get<double>(),
                s["scenarios"]["global-force"]["hybrid"]["min_volume_ratio"].get<double>(),
                s["scenarios"]["global-force"]["surface_only"]["min_volume_ratio"].get<double>(),
                (dir / "report.md").string().c_str());
          }};
}

}  // namespace medspring::cli
