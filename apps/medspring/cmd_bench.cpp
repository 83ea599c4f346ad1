#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_common.hpp"
#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"
#include "medspring/core/progress.hpp"
#include "medspring/interact/simulation.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/model/model_io.hpp"
#include "medspring/model/surface_model.hpp"
#include "roofline.hpp"
#include "solver_bench.hpp"

namespace medspring::cli {

namespace {

struct BenchArgs {
  std::string sizes = "642,2562,10242";
  std::string threads = "1,2";
  std::string engines = bench::has_bullet() ? "symplectic,implicit,projective,chebyshev,bullet"
                                            : "symplectic,implicit,projective,chebyshev";
  std::vector<std::string> models;
  double seconds = 1.0;
  int iterations = 10;
  double tolerance = 0;
  double dt = 1e-3;
  bool json = false;
  bool accuracy = true;
  bool roofline = false;
};

std::vector<int> icosphere_levels(const std::string& sizes) {
  const std::map<int, int> level_of = {{642, 3}, {2562, 4}, {10242, 5}, {40962, 6}, {162, 2}};
  std::vector<int> levels;
  for (int v : parse_int_list(sizes, "--sizes")) {
    const auto it = level_of.find(v);
    if (it == level_of.end())
      throw InputError("--sizes " + sizes,
                       "expected icosphere sizes: 162, 642, 2562, 10242 or 40962");
    levels.push_back(it->second);
  }
  return levels;
}

std::vector<std::string> engine_names(std::string text) {
  for (char& c : text)
    if (c == ',') c = ' ';
  std::istringstream in(text);
  std::vector<std::string> engines;
  for (std::string w; in >> w;) engines.push_back(w);
  if (!bench::has_bullet() && std::find(engines.begin(), engines.end(), "bullet") != engines.end())
    throw InputError(
        "--engines bullet",
        "this medspring was built without its Bullet peer (MEDSPRING_WITH_BULLET=OFF)");
  return engines;
}

// The cases the flags ask for, from the icospheres' matrix or the models'.
std::vector<bench::BenchCase> selected_cases(const BenchArgs& a, const std::vector<int>& levels) {
  const std::vector<int> threads = parse_int_list(a.threads, "--threads");
  const std::vector<std::string> engines = engine_names(a.engines);
  for (const std::string& m : a.models) read_model(m);  // a bad file stops here, before any timing
  const auto matrix = a.models.empty() ? bench::default_cases(levels, threads)
                                       : bench::model_cases(a.models, threads);
  std::vector<bench::BenchCase> cases;
  for (const auto& c : matrix) {
    const std::string name = c.engine == "bullet" ? "bullet" : bench::case_solver_name(c);
    if (std::find(engines.begin(), engines.end(), name) == engines.end()) continue;
    bench::BenchCase d = c;
    d.iterations = a.iterations;
    d.tolerance = a.tolerance;
    d.dt = a.dt;
    cases.push_back(d);
  }
  return cases;
}

void print_table(const std::vector<bench::BenchRecord>& records) {
  std::printf("%-16s %-10s %-11s %8s %8s %7s %12s %10s %9s %9s %9s\n", "model", "engine", "solver",
              "vertices", "springs", "threads", "steps/s", "us/step", "substeps", "its/step",
              "pole_mm");
  for (const auto& r : records)
    if (r.unstable)
      std::printf("%-16s %-10s %-11s %8d %8d %7d %12s\n", r.model.c_str(), r.config.engine.c_str(),
                  r.solver_name.c_str(), r.vertices, r.springs, r.config.threads, "unstable");
    else
      std::printf("%-16s %-10s %-11s %8d %8d %7d %12.0f %10.1f %9d %9.2f %9.2f\n", r.model.c_str(),
                  r.config.engine.c_str(), r.solver_name.c_str(), r.vertices, r.springs,
                  r.config.threads, r.steps_per_second, r.us_per_step, r.substeps,
                  r.iterations_per_step, r.tip_displacement_mm);
  std::vector<std::string> shown;
  for (const auto& r : records)
    if (!r.settings.empty() && std::find(shown.begin(), shown.end(), r.settings) == shown.end()) {
      std::printf("%s: %s\n", r.solver_name.c_str(), r.settings.c_str());
      shown.push_back(r.settings);
    }
}

// Two models (a hybrid and its surface alone): the first's cost against the second's per solver
// and thread count, the median of the rounds' ratios (the same spells).
void print_ratios(const std::vector<bench::BenchRecord>& records,
                  const std::vector<std::string>& models) {
  for (const auto& r : records)
    for (const auto& q : records)
      if (r.config.model_path == models[0] && q.config.model_path == models[1] &&
          r.solver_name == q.solver_name && r.config.threads == q.config.threads)
        std::printf("%s / %s steps/s, %s, %d thread%s: %.3f (median of 5 rounds' ratios)\n",
                    r.model.c_str(), q.model.c_str(), r.solver_name.c_str(), r.config.threads,
                    r.config.threads > 1 ? "s" : "", bench::batch_ratio(r, q));
}

// The fast solvers' accuracy, for each global step that was timed (NaN: the guard could not
// save a step at these settings).
void print_accuracy(const BenchArgs& a, const std::vector<int>& levels,
                    const std::vector<bench::BenchCase>& cases) {
  const auto accuracy = [](const auto& measure) -> std::pair<double, double> {
    try {
      return measure();
    } catch (const SimulationError&) {
      return {std::nan(""), std::nan("")};
    }
  };
  std::vector<GlobalStep> steps;
  for (const auto& c : cases)
    if (c.engine != "bullet" && c.solver == SolverKind::Projective &&
        std::find(steps.begin(), steps.end(), c.global_step) == steps.end())
      steps.push_back(c.global_step);
  const std::string settings =
      std::to_string(a.iterations) + " iterations" +
      (a.tolerance > 0 ? fmt::format(", tolerance {:g}", a.tolerance) : std::string());
  for (GlobalStep g : steps) {
    const char* label = g == GlobalStep::Chebyshev ? "chebyshev" : "projective";
    for (int level : a.models.empty() ? levels : std::vector<int>{}) {
      if (level > 5) continue;  // the converged reference takes too long beyond 10242 vertices
      const auto [mm, rel] = accuracy(
          [&] { return bench::projective_error(level, "", a.iterations, g, a.tolerance); });
      std::printf(
          "%s (%s) vs converged implicit Euler after 100 steps, %d vertices: %.2e mm RMS (%.2e of "
          "the motion)\n",
          label, settings.c_str(), 10 * (1 << (2 * level)) + 2, mm, rel);
    }
    for (const std::string& m : a.models) {
      const auto [mm, rel] =
          accuracy([&] { return bench::projective_error(0, m, a.iterations, g, a.tolerance); });
      std::printf(
          "%s (%s) vs projective converged (200 iterations) after 100 steps, %s: %.2e mm RMS (%.2e "
          "of the motion)\n",
          label, settings.c_str(), m.c_str(), mm, rel);
    }
  }
}

void run_bench(const BenchArgs& a) {
  if (!(a.dt > 0)) throw InputError("--dt", "expected a positive step in seconds");
  require_tolerance(a.tolerance, "--tolerance");
  if (!(a.seconds > 0)) throw InputError("--seconds", "expected a positive time per case");
  const std::vector<int> levels = icosphere_levels(a.sizes);
  const std::vector<bench::BenchCase> cases = selected_cases(a, levels);
  // The cases take turns, a batch each per round, so they share the machine's spells.
  Progress progress("bench", static_cast<long>(cases.size()), show_progress() && !a.json);
  const std::vector<bench::BenchRecord> records =
      bench::run_cases(cases, a.seconds, 5, [&](size_t k) {
        progress.update(static_cast<long>(k + 1), bench::case_solver_name(cases[k]));
      });
  progress.finish();
  if (a.json) {
    std::printf("%s\n", bench::to_json(records).c_str());
    return;
  }
  print_table(records);
  if (a.models.size() == 2) print_ratios(records, a.models);
  if (a.accuracy) print_accuracy(a, levels, cases);
}

nlohmann::json roofline_json(const bench::MachineLimits& m,
                             const std::vector<bench::RooflineRow>& rows) {
  nlohmann::json out = {{"machine",
                         {{"triad_gbs_1_thread", m.bandwidth_gbs_1},
                          {"triad_gbs_2_threads", m.bandwidth_gbs_2},
                          {"fma_gflops_avx2", m.fma_gflops_avx2},
                          {"fma_gflops_avx512", m.fma_gflops_avx512}}},
                        {"rows", nlohmann::json::array()}};
  for (const auto& r : rows)
    out["rows"].push_back({{"vertices", r.vertices},
                           {"springs", r.cost.springs},
                           {"incidences", r.cost.incidences},
                           {"flops", r.cost.flops},
                           {"bytes_touched", r.cost.bytes_touched},
                           {"bytes_streamed", r.cost.bytes_streamed},
                           {"seconds_per_iteration", r.seconds_per_iteration},
                           {"gflops", r.gflops},
                           {"gbs_streamed", r.gbs_streamed},
                           {"intensity", r.intensity},
                           {"working_set_bandwidth_gbs", r.bandwidth_gbs},
                           {"bound", r.bound},
                           {"bound_gflops", r.bound_gflops}});
  return out;
}

void print_roofline(const bench::MachineLimits& m, const std::vector<bench::RooflineRow>& rows) {
  std::printf(
      "machine: triad %.1f GB/s on 1 thread, %.1f on 2; FMA %.1f GFLOP/s (AVX2), %.1f (AVX-512) "
      "on 1 core\n",
      m.bandwidth_gbs_1, m.bandwidth_gbs_2, m.fma_gflops_avx2, m.fma_gflops_avx512);
  std::printf("%8s %8s %10s %10s %10s %9s %9s %9s %9s %8s %8s %8s %8s %8s\n", "vertices", "springs",
              "flops/it", "touched", "streamed", "flops/sp", "bytes/sp", "us/it", "GFLOP/s", "GB/s",
              "ws GB/s", "flop/B", "bound", "of bound");
  for (const auto& r : rows)
    std::printf(
        "%8d %8ld %10.3g %10.3g %10.3g %9.1f %9.1f %9.1f %9.2f %8.2f %8.1f %8.3f %8s %7.0f%%\n",
        r.vertices, r.cost.springs, r.cost.flops, r.cost.bytes_touched, r.cost.bytes_streamed,
        r.cost.flops / r.cost.springs, r.cost.bytes_streamed / r.cost.springs,
        1e6 * r.seconds_per_iteration, r.gflops, r.gbs_streamed, r.bandwidth_gbs, r.intensity,
        r.bound.c_str(), 100 * r.gflops / r.bound_gflops);
}

// The Chebyshev solver at a fixed iteration count on one thread, each size placed against the
// machine's measured limits.
void run_roofline(const BenchArgs& a) {
  const std::vector<int> levels = icosphere_levels(a.sizes);
  const bench::MachineLimits limits = bench::measure_machine();
  std::vector<bench::BenchCase> cases;
  for (int level : levels) {
    bench::BenchCase c;
    c.global_step = GlobalStep::Chebyshev;
    c.level = level;
    c.iterations = a.iterations;
    c.dt = a.dt;
    cases.push_back(c);
  }
  const auto records = bench::run_cases(cases, a.seconds, 5);
  std::vector<bench::RooflineRow> rows;
  for (size_t k = 0; k < cases.size(); ++k) {
    const auto& r = records[k];
    const bench::IterationCost cost =
        bench::chebyshev_iteration_cost(build_surface_model(make_icosphere(cases[k].level, 30)));
    rows.push_back(bench::roofline_row(r.vertices, cost,
                                       1e-6 * r.us_per_step / r.iterations_per_step, limits));
  }
  if (a.json)
    std::printf("%s\n", roofline_json(limits, rows).dump(2).c_str());
  else
    print_roofline(limits, rows);
}

}  // namespace

Command register_bench(CLI::App& app) {
  auto a = std::make_shared<BenchArgs>();
  CLI::App* sub = app.add_subcommand("bench",
                                     "Time the solvers (and Bullet's soft body) on icosphere "
                                     "surfaces pressed at a pole twice a second: steps per second");
  sub->add_option("--sizes", a->sizes, "Vertex counts (icospheres: 642, 2562, 10242, 40962)")
      ->capture_default_str();
  sub->add_option("--threads", a->threads,
                  "Thread counts to try (0: the solver times one thread and all cores in its "
                  "first steps and keeps the faster)")
      ->capture_default_str();
  sub->add_option("--engines", a->engines,
                  "symplectic, implicit, projective (direct global step), chebyshev (projective, "
                  "Chebyshev global step), bullet")
      ->capture_default_str();
  sub->add_option("--seconds", a->seconds,
                  "Time per case (5 rounds; the cases take turns, a batch each per round)")
      ->capture_default_str();
  sub->add_option("--iterations", a->iterations, "Projective and Bullet iterations")
      ->capture_default_str();
  sub->add_option("--tolerance", a->tolerance,
                  "Projective: stop a step's iterations once the update is below this fraction of "
                  "its motion (0: run them all)")
      ->capture_default_str();
  sub->add_option("--dt", a->dt, "Time step (s)")->capture_default_str();
  sub->add_option("--models", a->models,
                  "Time these model.json files instead of icospheres; with two (a hybrid and its "
                  "surface alone), also the first's steps/s over the second's")
      ->delimiter(',');
  sub->add_flag("--json", a->json, "Print the records as a JSON array instead of a table");
  sub->add_flag("!--no-accuracy", a->accuracy,
                "Skip the fast solver's distance to converged implicit Euler");
  sub->add_flag("--roofline", a->roofline,
                "Measure this machine's memory bandwidth and FMA peak, and place the Chebyshev "
                "solver's iterations at --sizes against them (bytes and operations counted from "
                "the kernels)");
  return {sub, [a] { a->roofline ? run_roofline(*a) : run_bench(*a); }};
}

}  // namespace medspring::cli
