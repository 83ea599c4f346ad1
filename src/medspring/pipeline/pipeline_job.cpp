#include <cmath>
#include <cstdio>
#include <filesystem>

#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"
#include "medspring/core/staged_output.hpp"
#include "medspring/model/model_io.hpp"
#include "medspring/pipeline/jobs.hpp"
#include "medspring/scenario/run.hpp"

namespace fs = std::filesystem;

namespace medspring {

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
  if (job.tune && !(job.tune_force_n > 0 && std::isfinite(job.tune_force_n)))
    throw InputError("--tune-force-n " + std::to_string(job.tune_force_n),
                     "expected a positive force in N");
  if (job.tune && !(job.tune_mm > 0 && std::isfinite(job.tune_mm)))
    throw InputError("--tune-mm " + std::to_string(job.tune_mm), "expected a positive depth in mm");
  if (job.ties_per_point < 0)
    throw InputError("--ties-per-point " + std::to_string(job.ties_per_point),
                     "expected 0 or more atoms per surface point");
  // Every stage's results replace a previous run's together, or not at all: a stage that fails
  // leaves the folder as it was.
  FolderEntriesTransaction outputs(
      dir, {"segment", "medial", "untuned", "tune", "hybrid.json", "surface_only.json", "simulate",
            "figures", "pipeline.json", "report.md"});
  nlohmann::json summary;
  SegmentJob seg = job.segment;
  seg.progress = job.progress;
  seg.out = (dir / "segment").string();
  if (seg.snapshots.empty()) seg.snapshots = "0,50,100,150";  // the paper's figure 2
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
  build.out = (dir / "untuned" / "hybrid.json").string();
  build.hybrid.ties_per_point = job.ties_per_point;
  fs::create_directories(dir / "untuned");
  const BuildResult built_hybrid = run_build(build);
  build.surface_only = true;
  build.out = (dir / "untuned" / "surface_only.json").string();
  const BuildResult built_surface = run_build(build);
  summary["hybrid"] = built_hybrid.report;
  summary["surface_only"] = built_surface.report;
  // Tune the hybrid; the surface-only model gets the same surface parameters.
  double surface_scale = 1, interior_scale = 1;
  if (job.tune) {
    logger().info(
        "pipeline: tuning the hybrid ({:.3g} N into the anterior pole should settle {:.3g} mm "
        "deep)",
        job.tune_force_n, job.tune_mm);
    TuneJob tune;
    tune.model = (dir / "untuned" / "hybrid.json").string();
    tune.out = (dir / "tune").string();
    tune.force = "0," + std::to_string(job.tune_force_n) + ",0";
    tune.target.radius_mm = 10;
    tune.target.min_mm = 0.95 * job.tune_mm;
    tune.target.max_mm = 1.05 * job.tune_mm;
    summary["tune"] = run_tune(tune);
    surface_scale = summary["tune"]["chosen"]["surface_scale"];
    interior_scale = summary["tune"]["chosen"]["interior_scale"];
  }
  const SpringModel hybrid = scaled_model(built_hybrid.model, surface_scale, interior_scale);
  const SpringModel surface = scaled_model(built_surface.model, surface_scale, 1.0);
  const nlohmann::json tuned = {{"surface_scale", surface_scale},
                                {"interior_scale", interior_scale}};
  nlohmann::json hybrid_prov = built_hybrid.provenance, surface_prov = built_surface.provenance;
  for (auto* p : {&hybrid_prov, &surface_prov}) (*p)["tune"] = tuned;
  hybrid_prov["built"] = "untuned/hybrid.json";
  surface_prov["built"] = "untuned/surface_only.json";
  write_model((dir / "hybrid.json").string(), hybrid, hybrid_prov, built_hybrid.report);
  write_model((dir / "surface_only.json").string(), surface, surface_prov, built_surface.report);
  nlohmann::json runs = nlohmann::json::object();
  RunOptions ro;
  ro.frame_every = job.frame_every;
  ro.progress = job.progress;
  std::map<std::string, Scenario> resolved;
  for (const std::string& name : job.scenarios) {
    // Resolved once, on the hybrid (the global force is sized for it), and run on both.
    const Scenario s = load_scenario(name, hybrid);
    resolved[s.name] = s;
    logger().info("pipeline: scenario {} on the hybrid and the surface-only models", s.name);
    runs[s.name]["hybrid"] =
        run_scenario(hybrid, s, (dir / "simulate" / s.name / "hybrid").string(), ro);
    runs[s.name]["surface_only"] =
        run_scenario(surface, s, (dir / "simulate" / s.name / "surface_only").string(), ro);
  }
  summary["scenarios"] = runs;
  logger().info("pipeline: figures");
  try {
    summary["figures"] = write_pipeline_figures(dir, hybrid, surface, resolved);
  } catch (const InputError& e) {
    // No OpenGL here: the numbers stand without the pictures.
    logger().warn("pipeline: no figures ({}); the report has the numbers only", e.what());
    summary["figures"] = {{"skipped", e.what()}};
  }
  write_file_atomic(dir / "pipeline.json", summary.dump(2) + "\n");
  std::string md = "# medspring pipeline report\n\n";
  md += "Input: `" + (job.segment.image.empty() ? job.segment.label_map : job.segment.image) +
        "`\n\n";
  md += pipeline_markdown(summary);
  write_file_atomic(dir / "report.md", md);
  outputs.commit();
  return summary;
}

std::string pipeline_markdown(const nlohmann::json& s) {
  std::string md;
  const auto& seg = s["segment"];
  md += "## Segmentation (`segment/`)\n\n";
  md += "Balloon surface: " + std::to_string(seg.value("vertices", 0)) + " vertices, volume " +
        num(seg["volume_ml"], 1) + " ml" +
        (seg.contains("dice") ? ", Dice " + num(seg["dice"], 3) + " against the reference"
                              : std::string()) +
        ".\n\n![slices with the balloon's outline](segment/preview.png)\n\n";
  const auto& med = s["medial"];
  md += "## Medial representation (`medial/`)\n\n";
  md += std::to_string(med.value("atoms", 0)) + " atoms on " +
        std::to_string(med.value("branches", 0)) + " skeleton branches, " +
        std::to_string(med.value("spokes", 0)) + " spokes; smallest atom clearance " +
        num(med["min_clearance_mm"], 1) + " mm.\n\n";
  const auto& h = s["hybrid"];
  md +=
      "## Models\n\n| model | points | springs (structural / angular / return / skeleton / tie) "
      "| surface points tied |\n|---|---|---|---|\n";
  for (const char* key : {"hybrid", "surface_only"}) {
    const auto& r = s[key];
    const auto& sp = r["springs"];
    md += std::string("| `") +
          (std::string(key) == "hybrid" ? "hybrid.json" : "surface_only.json") + "` | " +
          std::to_string(r.value("points", 0)) + " | " + std::to_string(sp.value("structural", 0)) +
          " / " + std::to_string(sp.value("angular", 0)) + " / " +
          std::to_string(sp.value("return", 0)) + " / " + std::to_string(sp.value("skeleton", 0)) +
          " / " + std::to_string(sp.value("tie", 0)) + " | " + num(r["tied_fraction"], 2) + " |\n";
  }
  md += "\nHybrid: " + std::to_string(h.value("spokes_kept", 0)) + " of " +
        std::to_string(h.value("spokes", 0)) + " paper spokes kept (" +
        std::to_string(h.value("spokes_dropped_taken", 0)) +
        " dropped: their surface point was taken), " + std::to_string(h.value("fill_in_ties", 0)) +
        " further ties" +
        (h.value("volume_modulus_pa", 0.0) > 0
             ? "; its enclosed volume (" + num(h["rest_volume_ml"], 1) +
                   " ml) resists change with a bulk modulus of " +
                   num(h["volume_modulus_pa"].get<double>() * 1e-3, 1) +
                   " kPa (`medspring build --bulk-modulus`)"
             : std::string()) +
        ".\n\n";
  if (s.contains("tune")) {
    const auto& t = s["tune"];
    const auto& p = t["paper"];
    const auto& c = t["calibrator"];
    md +=
        "## Tuning (`tune/`)\n\nTarget: " + num(t["force_n"][1], 2) +
        " N into the anterior pole (within " + num(t["radius_mm"], 0) + " mm) settles it " +
        num(t["min_mm"], 2) + " to " + num(t["max_mm"], 2) +
        " mm deep. The paper's scheme (x1.5 / x0.5, 3 starts): " +
        (p["converged"].get<bool>()
             ? "reached it after " + num(p["evaluations_to_target"], 0) + " evaluations"
             : "never reached it in " + std::to_string(p["evaluations"].get<int>()) +
                   " evaluations") +
        (p["oscillates"].get<bool>() ? ", oscillating across the range" : "") +
        ". The calibrator: " +
        (c["converged"].get<bool>()
             ? "reached it after " + num(c["evaluations_to_target"], 0) + " evaluations"
             : "missed it after " + std::to_string(c["evaluations"].get<int>()) + " evaluations") +
        ". Chosen: surface x" + num(t["chosen"]["surface_scale"], 3) + ", interior x" +
        num(t["chosen"]["interior_scale"], 3) +
        " (both models take the surface's).\n\n![settled displacement per "
        "evaluation](tune/tune.png)\n\n";
  }
  if (s.contains("figures") && s["figures"].contains("model")) {
    const auto& f = s["figures"];
    md += "## Figures (`figures/`)\n\n";
    if (f.contains("balloon"))
      md +=
          "The balloon at iterations 0, 50, 100 and 150, and the final surface (the paper's figure "
          "2):\n\n![balloon](figures/balloon.png)\n\n";
    md +=
        "The surface model, the skeleton with its spokes, and the hybrid (figure "
        "6):\n\n![models](figures/model.png)\n\n";
    if (f.contains("scenarios")) {
      std::string panels;
      for (const auto& p : f["scenarios_panels"])
        panels += (panels.empty() ? "" : ", ") + p.get<std::string>();
      md += "The hybrid: " + panels +
            " (figure 7; blue: displaced, up to the largest displacement "
            "shown):\n\n![scenarios](figures/scenarios.png)\n\n";
    }
    if (f.contains("global_force"))
      md +=
          "The same global force on the hybrid (left) and the surface alone (right):\n\n![global "
          "force](figures/global-force.png)\n\n";
  }
  md +=
      "## Scenarios (`simulate/<scenario>/<model>/`: frames.pvd for ParaView, metrics.csv, "
      "summary.json)\n\n";
  md +=
      "| scenario | model | lowest volume ratio | inverted triangles (most) | self-intersections "
      "(most) | max displacement (mm) | "
      "back to rest (< 0.5 mm RMS) after release (s) | steps/s "
      "|\n|---|---|---|---|---|---|---|---|\n";
  for (const auto& [name, runs] : s["scenarios"].items())
    for (const char* key : {"hybrid", "surface_only"}) {
      const auto& r = runs[key];
      md += "| " + name + " | " + key + " | " + num(r["min_volume_ratio"], 3) + " | " +
            std::to_string(r.value("max_inverted_triangles", 0)) + " | " +
            std::to_string(r.value("max_self_intersections", 0)) + " | " +
            num(r["max_displacement_mm"], 1) + " | " +
            (r["last_release_s"].get<double>() > 0 ? num(r["return_to_rest_s"], 2)
                                                   : std::string("-")) +
            " | " + num(r["steps_per_second"], 0) + " |\n";
    }
  return md;
}

}  // namespace medspring
