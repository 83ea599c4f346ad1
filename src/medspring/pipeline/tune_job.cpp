#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <sstream>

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

namespace {

// The paper's starts (surface and interior factors): as given, softer and stiffer.
const std::vector<std::array<double, 2>> kPaperStarts = {{1.0, 1.0}, {0.25, 0.25}, {4.0, 4.0}};

// What a tune job found: every evaluation, the plot's series, the summary (tune.json) and the
// setting chosen.
struct TuneOutcome {
  nlohmann::json summary;
  std::vector<TuneStep> steps;
  std::vector<PlotSeries> series;
  TuneStep chosen;
};

TuneTarget job_target(const TuneJob& job, const SpringModel& model) {
  TuneTarget t = job.target;
  t.force_n = parse_vec3(job.force, "--force-n");
  t.point = job.point >= 0
                ? job.point
                : extreme_surface_point(model, pole_direction(job.pole, "--pole " + job.pole));
  if (job.iterations < 1) throw InputError("--iterations", "expected at least 1");
  return t;
}

nlohmann::json result_json(const TuneResult& r) {
  return {{"converged", r.converged},
          {"evaluations", r.steps.size()},
          {"evaluations_to_target",
           r.iterations_to_target >= 0 ? nlohmann::json(r.iterations_to_target) : nlohmann::json()},
          {"oscillates", r.oscillates},
          {"best",
           {{"surface_scale", r.best.surface_scale},
            {"interior_scale", r.best.interior_scale},
            {"displacement_mm", r.best.displacement_mm}}}};
}

// Displacement per evaluation of one start (or the calibrator's), for tune.png.
PlotSeries series_of(const std::vector<TuneStep>& steps, int start, std::array<std::uint8_t, 3> c,
                     const std::string& label) {
  PlotSeries s;
  s.color = c;
  s.label = label;
  for (const TuneStep& k : steps)
    if (k.start == start) s.points.push_back({static_cast<double>(k.iteration), k.displacement_mm});
  return s;
}

// The paper's scheme and/or the calibrator, as job.method asks; the calibrator's result when
// it converged, else the paper's.
TuneOutcome search(const TuneJob& job, const SpringModel& model, const TuneTarget& t,
                   TuneScaling scaling) {
  const std::array<std::array<std::uint8_t, 3>, 4> colors{
      {{200, 60, 40}, {230, 150, 20}, {150, 60, 180}, {40, 40, 40}}};
  TuneOutcome out;
  bool have = false;
  auto add = [&](const char* name, const TuneResult& r) {
    out.steps.insert(out.steps.end(), r.steps.begin(), r.steps.end());
    out.summary[name] = result_json(r);
    if (r.converged || !have) {
      out.chosen = r.best;
      have = true;
    }
  };
  if (job.method != "calibrate") {
    logger().info("tune: the paper's scheme from {} starts", kPaperStarts.size());
    const TuneResult p = tune_paper(model, t, kPaperStarts, job.iterations, scaling);
    add("paper", p);
    for (int st = 0; st < static_cast<int>(kPaperStarts.size()); ++st)
      out.series.push_back(
          series_of(p.steps, st, colors[st],
                    fmt::format("the paper's scheme from x{:g}", kPaperStarts[st][0])));
  }
  if (job.method != "paper") {
    logger().info("tune: calibrator");
    const TuneResult c = calibrate(model, t, job.iterations, scaling);
    add("calibrator", c);
    out.series.push_back(series_of(c.steps, 0, colors[3], "the calibrator"));
  }
  return out;
}

// job.scales, "S" or "S,SI": the setting to apply, without a search.
TuneOutcome given_scales(const TuneJob& job) {
  std::string text = job.scales;
  for (char& ch : text)
    if (ch == ',') ch = ' ';
  std::istringstream in(text);
  double s = 0, si = 0;
  std::string rest;
  const bool two = static_cast<bool>(in >> s) && static_cast<bool>(in >> si);
  if (!two) si = s;
  if (!(s > 0 && std::isfinite(s)) || !(si > 0 && std::isfinite(si)) || (in >> rest))
    throw InputError("--scales " + job.scales,
                     "expected one or two positive factors: surface[,interior]");
  TuneOutcome out;
  out.chosen.method = "given";
  out.chosen.surface_scale = s;
  out.chosen.interior_scale = si;
  return out;
}

void write_outputs(const TuneJob& job, const SpringModel& model, const nlohmann::json& provenance,
                   const TuneTarget& t, TuneScaling scaling, const TuneOutcome& o) {
  StagedOutput out(job.out);
  out.write("tune.csv", tune_csv(o.steps));
  write_png(out.stage("tune.png"),
            plot_lines(o.series,
                       {"Tuning: the settled displacement under " +
                            fmt::format("{:.3g}", t.force_n.norm()) + " N",
                        "evaluation", "settled displacement (mm, log scale)"},
                       {PlotBand{t.min_mm, t.max_mm, {215, 240, 215}, "the target range"}}, 640,
                       400, true));
  nlohmann::json prov = provenance;
  prov["tuned_from"] = job.model;
  prov["tune"] = o.summary["chosen"];
  const SpringModel tuned =
      scaled_model(model, o.chosen.surface_scale, o.chosen.interior_scale, scaling);
  out.write("tuned_model.json", model_to_json(tuned, prov).dump(1) + "\n");
  out.write("tune.json", o.summary.dump(2) + "\n");
  out.commit();
}

}  // namespace

nlohmann::json run_tune(const TuneJob& job) {
  nlohmann::json provenance;
  const SpringModel model = read_model(job.model, &provenance);
  const TuneTarget t = job_target(job, model);
  const TuneScaling scaling = parse_tune_scaling(job.scaling, "--scaling");
  TuneOutcome o = job.scales.empty() ? search(job, model, t, scaling) : given_scales(job);
  nlohmann::json summary = {
      {"model", job.model},       {"point", t.point},   {"force_n", to_json(t.force_n)},
      {"radius_mm", t.radius_mm}, {"min_mm", t.min_mm}, {"max_mm", t.max_mm}};
  if (o.summary.is_object()) summary.update(o.summary);
  summary["chosen"] = {{"method", o.chosen.method},
                       {"surface_scale", o.chosen.surface_scale},
                       {"interior_scale", o.chosen.interior_scale},
                       {"displacement_mm", o.chosen.displacement_mm}};
  if (scaling != TuneScaling::Stiffness) summary["chosen"]["scaling"] = tune_scaling_name(scaling);
  summary["plot"] =
      "tune.png: settled displacement (mm, log scale) against evaluation for each of the paper's "
      "starts and the calibrator, over the target range";
  o.summary = summary;
  write_outputs(job, model, provenance, t, scaling, o);
  return summary;
}

}  // namespace medspring
