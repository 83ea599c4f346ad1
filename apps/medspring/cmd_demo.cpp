#include <cstdio>
#include <filesystem>
#include <fstream>

#include "commands.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/staged_output.hpp"
#include "image/mask_ops.hpp"
#include "image/phantom.hpp"
#include "image/volume_io.hpp"

namespace fs = std::filesystem;

namespace medspring::cli {

Command register_demo(CLI::App& app) {
  auto out = std::make_shared<std::string>("medspring-demo");
  CLI::App* sub = app.add_subcommand("demo", "Generate the kidney phantom, segment it, and write a short report");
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
            SegmentJob job;
            job.image = (dir / "phantom" / "ct.nii.gz").string();
            const Vec3 ras = lps_to_ras(p.center_lps);
            job.seed.ras = std::to_string(ras.x()) + "," + std::to_string(ras.y()) + "," + std::to_string(ras.z());
            job.out = (dir / "segment").string();
            job.reference = (dir / "phantom" / "truth_mask.nii.gz").string();
            job.snapshots = "0,50,100,150";
            const nlohmann::json s = run_segment(job);

            std::string md;
            md += "# medspring demo report\n\n";
            md += "Input: a generated kidney phantom (`phantom/ct.nii.gz`, " + std::to_string(p.ct.geometry.size[0]) + "x" +
                  std::to_string(p.ct.geometry.size[1]) + "x" + std::to_string(p.ct.geometry.size[2]) +
                  " voxels) with its exact mask (`phantom/truth_mask.nii.gz`).\n\n";
            md += "## Balloon segmentation (`segment/`)\n\n";
            md += "Seed (RAS mm): " + s["input"]["seed"]["ras_mm"].dump() + "\n\n";
            md += "| measure | value |\n|---|---|\n";
            auto row = [&](const std::string& k, const std::string& v) { md += "| " + k + " | " + v + " |\n"; };
            auto num = [](double x, int digits) {
              char b[64];
              std::snprintf(b, sizeof b, "%.*f", digits, x);
              return std::string(b);
            };
            row("status", s["status"].get<std::string>());
            row("iterations", std::to_string(s["iterations"].get<int>()));
            row("vertices / faces", std::to_string(s["vertices"].get<int>()) + " / " + std::to_string(s["faces"].get<int>()));
            row("volume (ml)", num(s["volume_ml"], 1));
            row("edge length cv", num(s["edge_length_cv"], 3));
            row("valence-6 fraction", num(s["valence6_fraction"], 3));
            row("closed, manifold, genus", std::string(s["closed"].get<bool>() ? "yes" : "no") + ", " +
                                               (s["manifold"].get<bool>() ? "yes" : "no") + ", " + std::to_string(s["genus"].get<int>()));
            row("self-intersections", std::to_string(s["self_intersections"].get<int>()));
            row("Dice vs exact mask", num(s["dice"], 4));
            row("mean surface distance (mm)", num(s["mean_surface_distance_mm"], 2));
            row("Hausdorff 95 (mm)", num(s["hausdorff95_mm"], 2));
            row("seconds", num(s["seconds"], 2));
            md += "\n![axial, coronal and sagittal slices: balloon outline red, exact mask green](segment/preview.png)\n";
            md += "\nSnapshots of the balloon at iterations 0, 50, 100, 150 are in `segment/snapshots/`.\n";
            md += "Open `segment/surface.ply` and `phantom/ct.nii.gz` together in 3D Slicer or ParaView: both are in LPS millimetres.\n";
            write_file_atomic(dir / "report.md", md);
            std::printf("demo: dice %.4f against the phantom's exact mask; report at %s\n", s["dice"].get<double>(),
                        (dir / "report.md").string().c_str());
          }};
}

}  // namespace medspring::cli
