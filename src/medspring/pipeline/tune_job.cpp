#include <fmt/format.h>

#include <cstdio>

#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"
#include "medspring/core/plot.hpp"
#include "medspring/core/staged_output.hpp"
#include "medspring/interact/interaction.hpp"
#include "medspring/model/model_io.hpp"
#include "medspring/pipeline/jobs.hpp"
#include "medspring/scenario/scenario.hpp"
#include "medspring/tune/tune.hpp"

namespace medspring {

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
    const char* starts[] = {"the paper's scheme from x1", "the paper's scheme from x0.25",
                            "the paper's scheme from x4"};
    for (int st = 0; st < 3; ++st) {
      PlotSeries s;
      s.color = colors[st];
      s.label = starts[st];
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
    s.label = "the calibrator";
    for (const TuneStep& k : c.steps)
      s.points.push_back({static_cast<double>(k.iteration), k.displacement_mm});
    series.push_back(s);
  }
  summary["chosen"] = {{"method", best.method},
                       {"surface_scale", best.surface_scale},
                       {"interior_scale", best.interior_scale},
                       {"displacement_mm", best.displacement_mm}};
  summary["plot"] =
      "tune.png: settled displacement (mm, log scale) against evaluation for each of the paper's "
      "starts and the calibrator, over the target range";
  StagedOutput out(job.out);
  out.write("tune.csv", tune_csv(all));
  write_png(out.stage("tune.png"),
            plot_lines(series,
                       {"Tuning: the settled displacement under " +
                            fmt::format("{:.3g}", t.force_n.norm()) + " N",
                        "evaluation", "settled displacement (mm, log scale)"},
                       {PlotBand{t.min_mm, t.max_mm, {215, 240, 215}, "the target range"}}, 640,
                       400, true));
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

}  // namespace medspring
