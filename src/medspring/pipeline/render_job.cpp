#include <cstdio>
#include <filesystem>
#include <map>

#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"
#include "medspring/core/staged_output.hpp"
#include "medspring/mesh/io/mesh_io.hpp"
#include "medspring/model/model_io.hpp"
#include "medspring/pipeline/jobs.hpp"
#include "medspring/render/figures.hpp"

namespace fs = std::filesystem;

namespace medspring {

namespace {

// Figure 2's surfaces from a `medspring segment` folder: its snapshots in order, then the
// final surface (those that are there).
std::vector<TriMesh> balloon_meshes(const fs::path& segment_dir) {
  std::vector<fs::path> files;
  std::error_code ec;
  if (fs::is_directory(segment_dir / "snapshots", ec))
    for (const auto& e : fs::directory_iterator(segment_dir / "snapshots"))
      files.push_back(e.path());
  std::sort(files.begin(), files.end());
  if (fs::exists(segment_dir / "surface.ply", ec)) files.push_back(segment_dir / "surface.ply");
  std::vector<TriMesh> meshes;
  for (const fs::path& f : files) meshes.push_back(read_mesh(f));
  return meshes;
}

FigureOptions view_options(const std::string& view) {
  FigureOptions o;
  // The camera looks from the named side toward the organ.
  o.view_dir = -pole_direction(view, "--view " + view);
  o.up = (view == "superior" || view == "inferior") ? Vec3(0, -1, 0) : Vec3(0, 0, 1);
  return o;
}

}  // namespace

std::vector<double> default_frame_times(const Scenario& s) {
  // Rest, the first action at its fullest (its end or the end of its path), and the end.
  double peak = 0;
  if (!s.actions.empty()) {
    const Action& a = s.actions.front();
    peak = a.end < 1e299 ? a.end : (!a.path_t.empty() ? a.path_t.back() : a.start + a.ramp);
  }
  peak = std::min(peak, s.duration);
  std::vector<double> t = {0.0};
  if (peak > 0) t.push_back(peak);
  if (s.duration > peak) t.push_back(s.duration);
  return t;
}

namespace {

RgbImage render_figure(const RenderJob& job) {
  OffscreenRenderer renderer(job.width, job.height);
  logger().debug("render: {}", renderer.device());
  const FigureOptions o = view_options(job.view);
  if (!job.balloon.empty()) {
    const std::vector<TriMesh> meshes = balloon_meshes(job.balloon);
    if (meshes.empty())
      throw InputError(
          "--balloon " + job.balloon,
          "holds no snapshots/ or surface.ply; expected a `medspring segment` output folder");
    return surfaces_figure(renderer, meshes, o);
  }
  const SpringModel model = read_model(job.model);
  if (job.scenario.empty()) return model_figure(renderer, model, o);
  const Scenario s = load_scenario(job.scenario, model);
  std::vector<double> times;
  if (job.times.empty()) {
    times = default_frame_times(s);
  } else {
    std::string t = job.times;
    for (char& c : t)
      if (c == ',') c = ' ';
    std::istringstream in(t);
    double v;
    while (in >> v) times.push_back(v);
    if (!in.eof() || times.empty())
      throw InputError("--times " + job.times,
                       "expected times in seconds separated by commas, like 0,1.5");
  }
  const ScenarioFrames frames = scenario_frames(model, s, times);
  std::vector<FramePanel> panels;
  for (const Eigen::VectorXd& x : frames.positions) panels.push_back({&model, x});
  return frames_figure(renderer, panels, o);
}

}  // namespace

void run_render(const RenderJob& job) {
  if ((job.model.empty()) == (job.balloon.empty()))
    throw InputError(
        "render",
        "expected either --model (figure 6, or frames of --scenario) or --balloon (figure 2)");
  if (!job.scenario.empty() && job.model.empty()) throw InputError("--scenario", "needs --model");
  const RgbImage image = render_figure(job);
  write_file_atomic(job.out, encode_png(image));
}

nlohmann::json write_pipeline_figures(const fs::path& dir, const SpringModel& hybrid,
                                      const SpringModel& surface,
                                      const std::map<std::string, Scenario>& scenarios) {
  OffscreenRenderer renderer(400, 480);
  const FigureOptions o;
  StagedOutput out(dir / "figures");
  nlohmann::json made = nlohmann::json::object();
  write_png(out.stage("balloon.png"),
            surfaces_figure(renderer, balloon_meshes(dir / "segment"), o));
  made["balloon"] = "figures/balloon.png";
  write_png(out.stage("model.png"), model_figure(renderer, hybrid, o));
  made["model"] = "figures/model.png";
  // Figure 7 on the hybrid: rest, then each scenario at its fullest (release: at its end).
  std::vector<FramePanel> fig7 = {{&hybrid, hybrid.rest_positions}};
  std::vector<std::string> shown = {"rest"};
  for (const char* name : {"global-force", "grasp", "release"}) {
    const auto it = scenarios.find(name);
    if (it == scenarios.end()) continue;
    const std::vector<double> t = default_frame_times(it->second);
    const double when =
        std::string(name) == "release" ? t.back() : t[std::min<size_t>(1, t.size() - 1)];
    fig7.push_back({&hybrid, scenario_frames(hybrid, it->second, {when}).positions[0]});
    shown.push_back(std::string(name) + " at " + std::to_string(when).substr(0, 4) + " s");
    if (std::string(name) == "global-force") {
      // The paper's comparison: the same push on the hybrid and on the surface alone.
      write_png(
          out.stage("global-force.png"),
          frames_figure(renderer,
                        {{&hybrid, fig7.back().x},
                         {&surface, scenario_frames(surface, it->second, {when}).positions[0]}},
                        o));
      made["global_force"] = "figures/global-force.png";
    }
  }
  if (fig7.size() > 1) {
    write_png(out.stage("scenarios.png"), frames_figure(renderer, fig7, o));
    made["scenarios"] = "figures/scenarios.png";
    made["scenarios_panels"] = shown;
  }
  out.commit();
  return made;
}

}  // namespace medspring
