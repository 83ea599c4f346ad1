#include <cstdio>

#include "commands.hpp"
#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"
#include "medspring/core/plot.hpp"
#include "medspring/core/staged_output.hpp"
#include "medspring/interact/interaction.hpp"
#include "medspring/model/model_io.hpp"
#include "medspring/scenario/scenario.hpp"
#include "medspring/tune/tune.hpp"

namespace medspring::cli {

nlohmann::json run_tune(const TuneJob& job) {
  nlohmann::json provenance;
  const SpringModel model = read_model(job.model, &provenance);
  TuneTarget t = job.target;
  t.force_n = parse_vec3(job.force, "--force-n");
  if (job.point >= 0) {
    t.point = job.point;
  } else {
    t.point = extreme_surface_point(model, pole_direction(job.pole, "--pole " + job.pole));
  }
  if (job.iterations < 1) throw InputError("--iterations", "expected at least 1");
  nlohmann::json summary = {
      {"model", job.model},       {"point", t.point},   {"force_n", to_json(t.force_n)},
      {"radius_mm", t.radius_mm}, {"min_mm", t.min_mm}, {"max_mm", t.max_mm}};
  std::vector<TuneStep> all;
  std::vector<PlotSeries> series;
  const std::array<std::array<std::uint8_t, 3>, 4> colors{
      {{200, 60, 40}, {230, 150, 20}, {150, 60, 180}, {40, 40, 40}}};
  TuneStep best;
  bool have_best = false;
  auto add = [&](const char* name, const TuneResult& r) {
    all.insert(all.end(), r.steps.begin(), r.steps.end());
    summary[name] = {
        {"converged", r.converged},
        {"evaluations", r.steps.size()},
        {"evaluations_to_target",
         r.iterations_to_target >= 0 ? nlohmann::json(r.iterations_to_target) : nlohmann::json()},
        {"oscillates", r.oscillates},
        {"best",
         {{"surface_scale", r.best.surface_scale},
          {"interior_scale", r.best.interior_scale},
          {"displacement_mm", r.best.displacement_mm}}}};
    if (r.converged || !have_best) {
      best = r.best;
      have_best = true;
    }
  };
  if (job.method != "calibrate") {
    logger().info("tune: the paper's scheme from 3 starts");
    const TuneResult p =
        tune_paper(model, t, {{1.0, 1.0}, {0.25, 0.25}, {4.0, 4.0}}, job.iterations);
    add("paper", p);
    for (int st = 0; st < 3; ++st) {
      PlotSeries s;
      s.color = colors[st];
      for (const TuneStep& k : p.steps)
        if (k.start == st)
          s.points.push_back({static_cast<double>(k.iteration), k.displacement_mm});
      series.push_back(s);
    }
  }
  if (job.method != "paper") {
    logger().info("tune: calibrator");
    const TuneResult c = calibrate(model, t, job.iterations);
    add("calibrator", c);
    PlotSeries s;
    s.color = colors[3];
    for (const TuneStep& k : c.steps)
      s.points.push_back({static_cast<double>(k.iteration), k.displacement_mm});
    series.push_back(s);
  }
  summary["chosen"] = {{"method", best.method},
                       {"surface_scale", best.surface_scale},
                       {"interior_scale", best.interior_scale},
                       {"displacement_mm", best.displacement_mm}};
  summary["plot"] =
      "tune.png: settled displacement (mm, log scale) against evaluation; paper's starts x1 red, "
      "x0.25 orange, x4 purple, calibrator black; the target range green";
  StagedOutput out(job.out);
  out.write("tune.csv", tune_csv(all));
  write_png(out.stage("tune.png"),
            plot_lines(series, {PlotBand{t.min_mm, t.max_mm}}, 640, 400, true));
  nlohmann::json prov = provenance;
  prov["tuned_from"] = job.model;
  prov["tune"] = summary["chosen"];
  out.write(
      "tuned_model.json",
      model_to_json(scaled_model(model, best.surface_scale, best.interior_scale), prov).dump(1) +
          "\n");
  out.write("tune.json", summary.dump(2) + "\n");
  out.commit();
  return summary;
}

Command register_tune(CLI::App& app) {
  auto a = std::make_shared<TuneJob>();
  CLI::App* sub = app.add_subcommand("tune",
                                     "Fit the model's stiffness to a force-displacement target "
                                     "(the paper's scheme and a calibrator)");
  sub->add_option("--model", a->model, "model.json from `medspring build`")->required();
  sub->add_option("--out", a->out, "Output folder: tune.csv, tune.png, tune.json, tuned_model.json")
      ->required();
  sub->add_option("--point", a->point, "Surface point to load (default: the --pole)");
  sub->add_option("--pole", a->pole,
                  "Load the extreme surface point this way: anterior, posterior, superior, ...")
      ->capture_default_str();
  sub->add_option("--force-n", a->force,
                  "Force on the point's neighbourhood (N, LPS x,y,z; default: 1 N into the "
                  "anterior surface)")
      ->capture_default_str();
  sub->add_option("--radius-mm", a->target.radius_mm,
                  "The load spreads over surface points within this radius")
      ->capture_default_str();
  sub->add_option("--min-mm", a->target.min_mm, "Smallest acceptable settled displacement (mm)")
      ->capture_default_str();
  sub->add_option("--max-mm", a->target.max_mm, "Largest acceptable settled displacement (mm)")
      ->capture_default_str();
  sub->add_option("--interior-min-mm", a->target.interior_min_mm,
                  "The paper's interior test: nearest atom's smallest displacement");
  sub->add_option("--interior-max-mm", a->target.interior_max_mm, "... and largest");
  sub->add_option("--iterations", a->iterations,
                  "Most evaluations per start (paper) or in all (calibrator)")
      ->capture_default_str();
  sub->add_option("--method", a->method, "paper, calibrate or both")
      ->check(CLI::IsMember({"paper", "calibrate", "both"}))
      ->capture_default_str();
  return {sub, [a] { std::printf("%s\n", run_tune(*a).dump(2).c_str()); }};
}

}  // namespace medspring::cli
