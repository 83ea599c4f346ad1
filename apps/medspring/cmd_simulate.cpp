#include <cstdio>

#include "cli_common.hpp"
#include "medspring/core/error.hpp"
#include "medspring/model/model_io.hpp"
#include "medspring/scenario/run.hpp"

namespace medspring::cli {

Command register_simulate(CLI::App& app) {
  struct Args {
    std::string model, scenario, out, solver, global_step, resume;
    int frame_every = 0, iterations = 0, threads = -1;
    double dt = 0, checkpoint_every = 0, stop_at = 0, tolerance = -1;
  };
  auto a = std::make_shared<Args>();
  CLI::App* sub =
      app.add_subcommand("simulate", "Run a scenario (a preset or a scenario file) on a model");
  sub->add_option("--model", a->model, "model.json from `medspring build`")->required();
  sub->add_option("--scenario", a->scenario,
                  "global-force, grasp, release, probe, or a scenario .json")
      ->required();
  sub->add_option("--out", a->out,
                  "Output folder: frames.pvd, frames/, metrics.csv, summary.json, scenario.json")
      ->required();
  sub->add_option("--frame-every", a->frame_every,
                  "Steps between frames (default: about 30 per simulated second; -1: none)");
  sub->add_option("--solver", a->solver,
                  "Override the scenario's solver: symplectic, implicit or projective");
  sub->add_option("--global-step", a->global_step,
                  "Override the projective solver's global step: auto, direct or chebyshev");
  sub->add_option("--iterations", a->iterations, "Override the scenario's iterations");
  sub->add_option("--tolerance", a->tolerance,
                  "Override the projective solver's early stop: the update's fraction of the "
                  "step's motion (0: every iteration)");
  sub->add_option("--dt", a->dt, "Override the scenario's time step (s)");
  sub->add_option(
      "--threads", a->threads,
      "Override the solver's threads (0: it times one thread and all cores in its first "
      "steps and keeps the faster)");
  sub->add_option("--checkpoint-every", a->checkpoint_every,
                  "Save the whole state to OUT/checkpoint.json every this many simulated seconds, "
                  "and at the end; "
                  "the outputs so far are committed first");
  sub->add_option("--resume", a->resume,
                  "Continue from a checkpoint.json (same --model, --scenario and overrides) into "
                  "--out, to the scenario's "
                  "end: the folder ends as the uninterrupted run's, bit for bit");
  sub->add_option("--stop-at", a->stop_at,
                  "End at the first step at or past this simulated time (s), after writing a "
                  "checkpoint there to --resume from");
  return {sub, [a] {
            const SpringModel model = read_model(a->model);
            Scenario s = load_scenario(a->scenario, model);
            if (!a->solver.empty()) s.simulation.solver.kind = parse_solver(a->solver, "--solver");
            if (!a->global_step.empty())
              s.simulation.solver.global_step = parse_global_step(a->global_step, "--global-step");
            if (a->iterations != 0) {
              if (a->iterations < 1)
                throw InputError("--iterations", "expected a whole number >= 1");
              s.simulation.solver.iterations = a->iterations;
            }
            if (a->tolerance != -1)
              s.simulation.solver.tolerance = require_tolerance(a->tolerance, "--tolerance");
            if (a->dt != 0) {
              if (!(a->dt > 0))
                throw InputError("--dt", "expected a positive time step in seconds");
              s.simulation.dt = a->dt;
            }
            if (a->threads != -1) {
              if (a->threads < 0) throw InputError("--threads", "expected a whole number >= 0");
              s.simulation.solver.threads = a->threads;
            }
            RunOptions o;
            o.frame_every = a->frame_every;
            o.checkpoint_every = a->checkpoint_every;
            o.resume = a->resume;
            o.stop_at = a->stop_at;
            o.model_file = a->model;
            o.progress = show_progress();
            const nlohmann::json summary = run_scenario(model, s, a->out, o);
            std::printf("%s\n", summary.dump(2).c_str());
          }};
}

}  // namespace medspring::cli
