#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "cli_common.hpp"
#include "medspring/core/error.hpp"
#include "medspring/core/progress.hpp"
#include "medspring/core/staged_output.hpp"
#include "medspring/model/model_io.hpp"
#include "medspring/scenario/soak.hpp"

namespace medspring::cli {

namespace {
struct SoakArgs {
  std::string model, out, solver = "projective", global_step = "auto";
  long steps = 1000000;
  unsigned long seed = 1;
  int iterations = 10;
  double dt = 1e-3, max_force = 2.0;
};

nlohmann::json soak_summary(const std::string& model, const SoakReport& r) {
  return {{"model", model},
          {"steps", r.steps},
          {"episodes", r.episodes.size()},
          {"finite", r.finite},
          {"recovered_steps", r.recovered_steps},
          {"max_settled_rms_mm", r.max_settled_rms_mm},
          {"first_settled_rms_mm", r.episodes.empty() ? 0.0 : r.episodes.front().settled_rms_mm},
          {"last_settled_rms_mm", r.episodes.empty() ? 0.0 : r.episodes.back().settled_rms_mm},
          {"rss_first_mb", r.rss_first_mb},
          {"rss_last_mb", r.rss_last_mb},
          {"peak_rss_mb", r.peak_rss_mb},
          {"wall_seconds", r.wall_seconds},
          {"steps_per_second", r.steps / std::max(1e-9, r.wall_seconds)}};
}

// soak.csv (one row per interaction) and soak.json into `out`.
void write_soak_files(const std::string& out, const SoakReport& r, const nlohmann::json& j) {
  std::string csv = "end_step,kind,peak_displacement_mm,settled_rms_mm,rss_mb\n";
  for (const SoakEpisode& e : r.episodes) {
    char row[160];
    std::snprintf(row, sizeof row, "%ld,%s,%.6g,%.6g,%.1f\n", e.end_step, e.kind,
                  e.peak_displacement_mm, e.settled_rms_mm, e.rss_mb);
    csv += row;
  }
  std::filesystem::create_directories(out);
  write_file_atomic(std::filesystem::path(out) / "soak.csv", csv);
  write_file_atomic(std::filesystem::path(out) / "soak.json", j.dump(2) + "\n");
}
}  // namespace

Command register_soak(CLI::App& app) {
  auto a = std::make_shared<SoakArgs>();
  CLI::App* sub =
      app.add_subcommand("soak",
                         "Random forces, grasps and probe presses for many steps: checks "
                         "the state stays finite, the rest shape does not "
                         "drift and memory stays flat");
  sub->add_option("--model", a->model, "model.json from `medspring build`")->required();
  sub->add_option("--out", a->out,
                  "Output folder: soak.csv (one row per interaction) and soak.json");
  sub->add_option("--steps", a->steps, "Steps in all")->capture_default_str();
  sub->add_option("--seed", a->seed, "Seed of the random interactions")->capture_default_str();
  sub->add_option("--solver", a->solver, "symplectic, implicit or projective")
      ->capture_default_str();
  sub->add_option("--global-step", a->global_step,
                  "Projective global step: auto, direct or chebyshev")
      ->capture_default_str();
  sub->add_option("--iterations", a->iterations, "Solver iterations")->capture_default_str();
  sub->add_option("--dt", a->dt, "Time step (s)")->capture_default_str();
  sub->add_option("--max-force-n", a->max_force, "Largest region force (N)")->capture_default_str();
  return {sub, [a] {
            if (a->steps < 1) throw InputError("--steps", "expected at least 1");
            if (!(a->dt > 0)) throw InputError("--dt", "expected a positive time step in seconds");
            if (a->iterations < 1) throw InputError("--iterations", "expected a whole number >= 1");
            if (!(a->max_force > 0))
              throw InputError("--max-force-n", "expected a positive force in newtons");
            SoakOptions o;
            o.simulation.solver.kind = parse_solver(a->solver, "--solver");
            o.simulation.solver.global_step = parse_global_step(a->global_step, "--global-step");
            o.simulation.solver.iterations = a->iterations;
            o.simulation.dt = a->dt;
            o.steps = a->steps;
            o.seed = a->seed;
            o.max_force_n = a->max_force;
            const SpringModel model = read_model(a->model);
            Progress bar("soak", a->steps, show_progress());
            const SoakReport r = run_soak(model, o, [&](long done, const SoakEpisode* ep) {
              if (!ep) return bar.update(done);
              char detail[96];
              std::snprintf(detail, sizeof detail, "%s: settled %.3f mm RMS, %.0f MB", ep->kind,
                            ep->settled_rms_mm, ep->rss_mb);
              bar.update(done, detail);
            });
            bar.finish();
            const nlohmann::json j = soak_summary(a->model, r);
            if (!a->out.empty()) write_soak_files(a->out, r, j);
            std::printf("%s\n", j.dump(2).c_str());
            if (!r.finite) throw SimulationError("soak: the state went non-finite");
          }};
}

}  // namespace medspring::cli
