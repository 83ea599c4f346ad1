#include <algorithm>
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

// The paper's figure 2: the balloon at these iterations.
constexpr const char* kBalloonSnapshots = "0,50,100,150";
// The tuning load spreads over the anterior pole within this radius (a few surface points at
// the paper's resolution), and the settled depth may miss its target by this share either way.
constexpr double kTuneRadiusMm = 10, kTuneTolerance = 0.05;
// Frames one scenario run may write per model: ten times the default's (about 30 per simulated
// second over a scenario of a few seconds), so `--frame-every 1` cannot fill a disk unasked.
constexpr long kMostFramesPerRun = 1000;

std::string num(const nlohmann::json& j, int digits) {
  if (!j.is_number()) return "-";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, j.get<double>());
  return b;
}

std::string count(const nlohmann::json& j, const char* key) {
  return std::to_string(j.value(key, 0));
}

void validate_pipeline(const PipelineJob& job) {
  if (job.out.empty()) throw InputError("--out", "missing; expected an output folder");
  if (job.tune && !(job.tune_force_n > 0 && std::isfinite(job.tune_force_n)))
    throw InputError("--tune-force-n " + std::to_string(job.tune_force_n),
                     "expected a positive force in N");
  if (job.tune && !(job.tune_mm > 0 && std::isfinite(job.tune_mm)))
    throw InputError("--tune-mm " + std::to_string(job.tune_mm), "expected a positive depth in mm");
  const int atoms = MedialOptions{}.atoms;
  if (job.ties_per_point && (*job.ties_per_point < 0 || *job.ties_per_point > atoms))
    throw InputError("--ties-per-point " + std::to_string(*job.ties_per_point),
                     "expected 0 to " + std::to_string(atoms) +
                         " atoms per surface point (the pipeline's medial representation has " +
                         std::to_string(atoms) + " atoms)");
  if (job.frame_every < -1)
    throw InputError("--frame-every " + std::to_string(job.frame_every),
                     "expected a number of steps between frames, 0 for the default or -1 for none");
  if (job.scenarios.empty())
    throw InputError("--scenarios", "is empty; expected presets or scenario files to run");
  for (const std::string& s : job.scenarios) {
    const std::string preset = preset_name(s);
    std::error_code ec;
    if (std::find(preset_names().begin(), preset_names().end(), preset) == preset_names().end() &&
        !fs::exists(s, ec))
      throw InputError("--scenarios " + s,
                       "is neither a preset (global-force, grasp, release, probe) nor an existing "
                       "file");
  }
}

std::string input_text(const SegmentJob& s) {
  if (!s.image.empty()) return "`" + s.image + "`";
  if (!s.label_map.empty()) return "`" + s.label_map + "`, label " + std::to_string(s.label);
  return "`" + s.mask + "` (a mask)";
}

MedialJob medial_job(const fs::path& dir) {
  MedialJob med;
  med.mask = (dir / "segment" / "mask.nii.gz").string();
  med.surface = (dir / "segment" / "surface.ply").string();
  med.out = (dir / "medial").string();
  return med;
}

struct Built {
  BuildResult hybrid, surface;
};

Built build_models(const PipelineJob& job, const fs::path& dir) {
  BuildJob build;
  build.surface = (dir / "segment" / "surface.ply").string();
  build.medial = (dir / "medial" / "medial.json").string();
  build.out = (dir / "untuned" / "hybrid.json").string();
  if (job.paper) build.hybrid = HybridOptions::paper();
  if (job.ties_per_point) build.hybrid.ties_per_point = *job.ties_per_point;
  fs::create_directories(dir / "untuned");
  Built b{run_build(build), {}};
  build.surface_only = true;
  build.out = (dir / "untuned" / "surface_only.json").string();
  b.surface = run_build(build);
  return b;
}

// Tunes the hybrid; returns the surface's and the interior's scale.
std::pair<double, double> tune_hybrid(const PipelineJob& job, const fs::path& dir,
                                      nlohmann::json& summary) {
  if (!job.tune) return {1.0, 1.0};
  logger().info(
      "pipeline: tuning the hybrid ({:.3g} N into the anterior pole should settle {:.3g} mm deep)",
      job.tune_force_n, job.tune_mm);
  TuneJob tune;
  tune.model = (dir / "untuned" / "hybrid.json").string();
  tune.out = (dir / "tune").string();
  tune.force = "0," + std::to_string(job.tune_force_n) + ",0";
  tune.target.radius_mm = kTuneRadiusMm;
  tune.target.min_mm = (1 - kTuneTolerance) * job.tune_mm;
  tune.target.max_mm = (1 + kTuneTolerance) * job.tune_mm;
  if (job.paper) tune.scaling = "paper";
  summary["tune"] = run_tune(tune);
  return {summary["tune"]["chosen"]["surface_scale"], summary["tune"]["chosen"]["interior_scale"]};
}

// The tuned models (the surface-only one takes the hybrid's surface parameters), written.
std::pair<SpringModel, SpringModel> write_tuned(const Built& b, std::pair<double, double> scale,
                                                TuneScaling scaling, const fs::path& dir) {
  const auto [surface_scale, interior_scale] = scale;
  SpringModel hybrid = scaled_model(b.hybrid.model, surface_scale, interior_scale, scaling);
  SpringModel surface = scaled_model(b.surface.model, surface_scale, 1.0, scaling);
  const nlohmann::json tuned = {{"surface_scale", surface_scale},
                                {"interior_scale", interior_scale}};
  nlohmann::json hybrid_prov = b.hybrid.provenance, surface_prov = b.surface.provenance;
  for (auto* p : {&hybrid_prov, &surface_prov}) (*p)["tune"] = tuned;
  hybrid_prov["built"] = "untuned/hybrid.json";
  surface_prov["built"] = "untuned/surface_only.json";
  write_model((dir / "hybrid.json").string(), hybrid, hybrid_prov, b.hybrid.report);
  write_model((dir / "surface_only.json").string(), surface, surface_prov, b.surface.report);
  return {std::move(hybrid), std::move(surface)};
}

// Each scenario resolved once, on the hybrid (the global force is sized for it), to run on both.
std::vector<Scenario> resolve_scenarios(const PipelineJob& job, const SpringModel& hybrid) {
  std::vector<Scenario> resolved;
  for (const std::string& name : job.scenarios) {
    const Scenario s = load_scenario(name, hybrid);
    const long steps = std::lround(s.duration / s.simulation.dt);
    const long frames = job.frame_every > 0 ? steps / job.frame_every + 1 : 0;
    if (frames > kMostFramesPerRun)
      throw InputError("--frame-every " + std::to_string(job.frame_every),
                       "scenario " + s.name + " would write " + std::to_string(frames) +
                           " frames per model; expected at most " +
                           std::to_string(kMostFramesPerRun) + " (--frame-every " +
                           std::to_string(steps / (kMostFramesPerRun - 1) + 1) +
                           " or more, 0 for the default, -1 for none)");
    resolved.push_back(s);
  }
  return resolved;
}

nlohmann::json run_scenarios(const PipelineJob& job, const std::vector<Scenario>& all,
                             const SpringModel& hybrid, const SpringModel& surface,
                             const fs::path& dir) {
  nlohmann::json runs = nlohmann::json::object();
  RunOptions ro;
  ro.frame_every = job.frame_every;
  ro.progress = job.progress;
  for (const Scenario& s : all) {
    logger().info("pipeline: scenario {} on the hybrid and the surface-only models", s.name);
    runs[s.name]["hybrid"] =
        run_scenario(hybrid, s, (dir / "simulate" / s.name / "hybrid").string(), ro);
    runs[s.name]["surface_only"] =
        run_scenario(surface, s, (dir / "simulate" / s.name / "surface_only").string(), ro);
  }
  return runs;
}

nlohmann::json figures(const PipelineJob& job, const fs::path& dir, const SpringModel& hybrid,
                       const SpringModel& surface, const std::map<std::string, Scenario>& all) {
  if (!job.figures) return {{"skipped", "--no-figures"}};
  logger().info("pipeline: figures");
  try {
    return write_pipeline_figures(dir, hybrid, surface, all);
  } catch (const InputError& e) {
    // No OpenGL here: the numbers stand without the pictures.
    logger().warn("pipeline: no figures ({}); the report has the numbers only", e.what());
    return {{"skipped", e.what()}};
  }
}

}  // namespace

nlohmann::json run_pipeline(const PipelineJob& job) {
  validate_pipeline(job);
  const fs::path dir(job.out);
  // Every stage's results replace a previous run's together, or not at all: a stage that fails
  // leaves the folder as it was.
  FolderEntriesTransaction outputs(
      dir, {"segment", "medial", "untuned", "tune", "hybrid.json", "surface_only.json", "simulate",
            "figures", "pipeline.json", "report.md"});
  nlohmann::json summary;
  summary["models"] = job.paper ? "the paper's (--paper)" : "medspring's defaults";
  SegmentJob seg = job.segment;
  seg.progress = job.progress;
  seg.out = (dir / "segment").string();
  if (seg.snapshots.empty()) seg.snapshots = kBalloonSnapshots;
  seg.vertices = job.vertices;
  logger().info("pipeline: segmenting");
  summary["segment"] = run_segment(seg);
  logger().info("pipeline: medial atoms and spokes");
  summary["medial"] = run_medial(medial_job(dir));
  const Built built = build_models(job, dir);
  summary["hybrid"] = built.hybrid.report;
  summary["surface_only"] = built.surface.report;
  const auto [hybrid, surface] =
      write_tuned(built, tune_hybrid(job, dir, summary),
                  job.paper ? TuneScaling::Paper : TuneScaling::Stiffness, dir);
  const std::vector<Scenario> resolved = resolve_scenarios(job, hybrid);
  summary["scenarios"] = run_scenarios(job, resolved, hybrid, surface, dir);
  std::map<std::string, Scenario> by_name;
  for (const Scenario& s : resolved) by_name[s.name] = s;
  summary["figures"] = figures(job, dir, hybrid, surface, by_name);
  write_file_atomic(dir / "pipeline.json", summary.dump(2) + "\n");
  write_file_atomic(dir / "report.md",
                    "# medspring pipeline report\n\nInput: " + input_text(job.segment) +
                        ". Models: " + summary["models"].get<std::string>() + ".\n\n" +
                        pipeline_markdown(summary));
  outputs.commit();
  return summary;
}

}  // namespace medspring

namespace medspring {

namespace {

std::string segment_markdown(const nlohmann::json& seg) {
  return "## Segmentation (`segment/`)\n\nBalloon surface: " + count(seg, "vertices") +
         " vertices, volume " + num(seg["volume_ml"], 1) + " ml" +
         (seg.contains("dice") ? ", Dice " + num(seg["dice"], 3) + " against the reference"
                               : std::string()) +
         ".\n\n![slices with the balloon's outline](segment/preview.png)\n\n";
}

std::string medial_markdown(const nlohmann::json& med) {
  return "## Medial representation (`medial/`)\n\n" + count(med, "atoms") + " atoms on " +
         count(med, "branches") + " skeleton branches, " + count(med, "spokes") +
         " spokes; smallest atom clearance " + num(med["min_clearance_mm"], 1) + " mm.\n\n";
}

std::string models_markdown(const nlohmann::json& s) {
  std::string md =
      "## Models\n\n| model | points | springs (structural / angular / return / skeleton / tie) "
      "| surface points tied |\n|---|---|---|---|\n";
  for (const char* key : {"hybrid", "surface_only"}) {
    const auto& r = s[key];
    const auto& sp = r["springs"];
    md += std::string("| `") + key + ".json` | " + count(r, "points") + " | " +
          count(sp, "structural") + " / " + count(sp, "angular") + " / " + count(sp, "return") +
          " / " + count(sp, "skeleton") + " / " + count(sp, "tie") + " | " +
          num(r["tied_fraction"], 2) + " |\n";
  }
  const auto& h = s["hybrid"];
  md += "\nHybrid: " + count(h, "spokes_kept") + " of " + count(h, "spokes") +
        " paper spokes kept (" + count(h, "spokes_dropped_taken") +
        " dropped: their surface point was taken), " + count(h, "fill_in_ties") + " further ties" +
        (h.value("volume_modulus_pa", 0.0) > 0
             ? "; its enclosed volume (" + num(h["rest_volume_ml"], 1) +
                   " ml) resists change with a bulk modulus of " +
                   num(h["volume_modulus_pa"].get<double>() * 1e-3, 1) +
                   " kPa (`medspring build --bulk-modulus`)"
             : std::string()) +
        ".\n\n";
  return md;
}

std::string reached(const nlohmann::json& r, const char* missed) {
  return r["converged"].get<bool>()
             ? "reached it after " + num(r["evaluations_to_target"], 0) + " evaluations"
             : std::string(missed) + " " + std::to_string(r["evaluations"].get<int>()) +
                   " evaluations";
}

std::string tune_markdown(const nlohmann::json& t) {
  const auto& p = t["paper"];
  return "## Tuning (`tune/`)\n\nTarget: " + num(t["force_n"][1], 2) +
         " N into the anterior pole (within " + num(t["radius_mm"], 0) + " mm) settles it " +
         num(t["min_mm"], 2) + " to " + num(t["max_mm"], 2) +
         " mm deep. The paper's scheme (x1.5 / x0.5, 3 starts): " +
         reached(p, "never reached it in") +
         (p["oscillates"].get<bool>() ? ", oscillating across the range" : "") +
         ". The calibrator: " + reached(t["calibrator"], "missed it after") +
         ". Chosen: surface x" + num(t["chosen"]["surface_scale"], 3) + ", interior x" +
         num(t["chosen"]["interior_scale"], 3) +
         " (both models take the surface's).\n\n![settled displacement per "
         "evaluation](tune/tune.png)\n\n";
}

std::string figures_markdown(const nlohmann::json& f) {
  std::string md = "## Figures (`figures/`)\n\n";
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
  return md;
}

std::string scenarios_markdown(const nlohmann::json& scenarios) {
  std::string md =
      "## Scenarios (`simulate/<scenario>/<model>/`: frames.pvd for ParaView, metrics.csv, "
      "summary.json)\n\n"
      "| scenario | model | lowest volume ratio | inverted triangles (most) | self-intersections "
      "(most) | max displacement (mm) | back to rest (< 0.5 mm RMS) after release (s) | steps/s "
      "|\n|---|---|---|---|---|---|---|---|\n";
  for (const auto& [name, runs] : scenarios.items())
    for (const char* key : {"hybrid", "surface_only"}) {
      const auto& r = runs[key];
      md += "| " + name + " | " + key + " | " + num(r["min_volume_ratio"], 3) + " | " +
            count(r, "max_inverted_triangles") + " | " + count(r, "max_self_intersections") +
            " | " + num(r["max_displacement_mm"], 1) + " | " +
            (r["last_release_s"].get<double>() > 0 ? num(r["return_to_rest_s"], 2)
                                                   : std::string("-")) +
            " | " + num(r["steps_per_second"], 0) + " |\n";
    }
  return md;
}

}  // namespace

std::string pipeline_markdown(const nlohmann::json& s) {
  std::string md =
      segment_markdown(s["segment"]) + medial_markdown(s["medial"]) + models_markdown(s);
  if (s.contains("tune")) md += tune_markdown(s["tune"]);
  if (s.contains("figures") && s["figures"].contains("model")) md += figures_markdown(s["figures"]);
  return md + scenarios_markdown(s["scenarios"]);
}

}  // namespace medspring
