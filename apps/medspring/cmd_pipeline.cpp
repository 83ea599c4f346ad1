#include <cstdio>
#include <filesystem>

#include "commands.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/staged_output.hpp"
#include "scenario/run.hpp"

namespace fs = std::filesystem;

namespace medspring::cli {

namespace {

std::string num(const nlohmann::json& j, int digits) {
  if (!j.is_number()) return "-";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, j.get<double>());
  return b;
}

}  // namespace

nlohmann::json run_pipeline(const PipelineJob& job) {
  const fs::path dir(job.out);
  nlohmann::json summary;
  SegmentJob seg = job.segment;
  seg.out = (dir / "segment").string();
  seg.vertices = job.vertices;
  logger().info("pipeline: segmenting");
  summary["segment"] = run_segment(seg);
  MedialJob med;
  med.mask = (dir / "segment" / "mask.nii.gz").string();
  med.surface = (dir / "segment" / "surface.ply").string();
  med.out = (dir / "medial").string();
  logger().info("pipeline: medial atoms and spokes");
  summary["medial"] = run_medial(med);
  BuildJob build;
  build.surface = med.surface;
  build.medial = (dir / "medial" / "medial.json").string();
  build.out = (dir / "hybrid.json").string();
  const BuildResult built_hybrid = run_build(build);
  build.surface_only = true;
  build.out = (dir / "surface_only.json").string();
  const BuildResult built_surface = run_build(build);
  summary["hybrid"] = built_hybrid.report;
  summary["surface_only"] = built_surface.report;
  const SpringModel& hybrid = built_hybrid.model;
  const SpringModel& surface = built_surface.model;
  nlohmann::json runs = nlohmann::json::object();
  RunOptions ro;
  ro.frame_every = job.frame_every;
  ro.progress = show_progress();
  for (const std::string& name : job.scenarios) {
    // Resolved once, on the hybrid (the global force is sized for it), and run on both.
    const Scenario s = load_scenario(name, hybrid);
    logger().info("pipeline: scenario {} on the hybrid and the surface-only models", s.name);
    runs[s.name]["hybrid"] = run_scenario(hybrid, s, (dir / "simulate" / s.name / "hybrid").string(), ro);
    runs[s.name]["surface_only"] = run_scenario(surface, s, (dir / "simulate" / s.name / "surface_only").string(), ro);
  }
  summary["scenarios"] = runs;
  write_file_atomic(dir / "pipeline.json", summary.dump(2) + "\n");
  std::string md = "# medspring pipeline report\n\n";
  md += "Input: `" + (job.segment.image.empty() ? job.segment.label_map : job.segment.image) + "`\n\n";
  md += pipeline_markdown(summary);
  write_file_atomic(dir / "report.md", md);
  return summary;
}

std::string pipeline_markdown(const nlohmann::json& s) {
  std::string md;
  const auto& seg = s["segment"];
  md += "## Segmentation (`segment/`)\n\n";
  md += "Balloon surface: " + std::to_string(seg.value("vertices", 0)) + " vertices, volume " + num(seg["volume_ml"], 1) +
        " ml" + (seg.contains("dice") ? ", Dice " + num(seg["dice"], 3) + " against the reference" : std::string()) +
        ".\n\n![slices with the balloon's outline](segment/preview.png)\n\n";
  const auto& med = s["medial"];
  md += "## Medial representation (`medial/`)\n\n";
  md += std::to_string(med.value("atoms", 0)) + " atoms on " + std::to_string(med.value("branches", 0)) +
        " skeleton branches, " + std::to_string(med.value("spokes", 0)) + " spokes; smallest atom clearance " +
        num(med["min_clearance_mm"], 1) + " mm.\n\n";
  const auto& h = s["hybrid"];
  md += "## Models\n\n| model | points | springs (structural / angular / return / skeleton / spoke) | surface points tied |\n|---|---|---|---|\n";
  for (const char* key : {"hybrid", "surface_only"}) {
    const auto& r = s[key];
    const auto& sp = r["springs"];
    md += std::string("| `") + (std::string(key) == "hybrid" ? "hybrid.json" : "surface_only.json") + "` | " +
          std::to_string(r.value("points", 0)) + " | " + std::to_string(sp.value("structural", 0)) + " / " +
          std::to_string(sp.value("angular", 0)) + " / " + std::to_string(sp.value("return", 0)) + " / " +
          std::to_string(sp.value("skeleton", 0)) + " / " + std::to_string(sp.value("spoke", 0)) + " | " +
          num(r["tied_fraction"], 2) + " |\n";
  }
  md += "\nHybrid: " + std::to_string(h.value("spokes_kept", 0)) + " of " + std::to_string(h.value("spokes", 0)) +
        " paper spokes kept (" + std::to_string(h.value("spokes_dropped_taken", 0)) + " dropped: their surface point was taken), " +
        std::to_string(h.value("fill_in_ties", 0)) + " further ties.\n\n";
  md += "## Scenarios (`simulate/<scenario>/<model>/`: frames.pvd for ParaView, metrics.csv, summary.json)\n\n";
  md += "| scenario | model | lowest volume ratio | inverted triangles (most) | self-intersections (most) | max displacement (mm) | "
        "back to rest (< 0.5 mm RMS) after release (s) | steps/s |\n|---|---|---|---|---|---|---|---|\n";
  for (const auto& [name, runs] : s["scenarios"].items())
    for (const char* key : {"hybrid", "surface_only"}) {
      const auto& r = runs[key];
      md += "| " + name + " | " + key + " | " + num(r["min_volume_ratio"], 3) + " | " +
            std::to_string(r.value("max_inverted_triangles", 0)) + " | " + std::to_string(r.value("max_self_intersections", 0)) +
            " | " + num(r["max_displacement_mm"], 1) + " | " +
            (r["last_release_s"].get<double>() > 0 ? num(r["return_to_rest_s"], 2) : std::string("-")) + " | " +
            num(r["steps_per_second"], 0) + " |\n";
    }
  return md;
}

Command register_pipeline(CLI::App& app) {
  auto job = std::make_shared<PipelineJob>();
  CLI::App* sub = app.add_subcommand("pipeline", "Segment, medial, build (hybrid and surface-only) and simulate in one go");
  sub->add_option("--image", job->segment.image, "CT volume: .nii, .nii.gz, .nrrd, .mha, or a DICOM folder")->required();
  job->segment.seed.add_to(sub);
  sub->add_option("--reference", job->segment.reference, "Reference mask or label map to score the segmentation against");
  sub->add_option("--reference-label", job->segment.reference_label, "Label id in the reference");
  sub->add_option("--vertices", job->vertices, "Surface vertices (the paper's kidney: 458)")->capture_default_str();
  sub->add_option("--scenarios", job->scenarios, "Presets or scenario files to run on both models")->delimiter(',')->capture_default_str();
  sub->add_option("--frame-every", job->frame_every, "Steps between frames (default: about 30 per simulated second; -1: none)");
  sub->add_option("--out", job->out, "Output folder")->required();
  return {sub, [job] {
            const nlohmann::json s = run_pipeline(*job);
            std::printf("pipeline: report at %s\n", (fs::path(job->out) / "report.md").string().c_str());
            for (const auto& [name, runs] : s["scenarios"].items())
              std::printf("  %-13s lowest volume ratio: hybrid %.3f, surface-only %.3f; inverted triangles: %d vs %d\n", name.c_str(),
                          runs["hybrid"]["min_volume_ratio"].get<double>(), runs["surface_only"]["min_volume_ratio"].get<double>(),
                          runs["hybrid"]["max_inverted_triangles"].get<int>(),
                          runs["surface_only"]["max_inverted_triangles"].get<int>());
          }};
}

}  // namespace medspring::cli
