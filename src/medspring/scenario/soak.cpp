#include "medspring/scenario/soak.hpp"

#include <chrono>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

namespace medspring {

std::pair<double, double> process_memory_mb() {
  std::ifstream in("/proc/self/status");
  std::string line;
  double rss = 0, peak = 0;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string key;
    double kb = 0;
    s >> key >> kb;
    if (key == "VmRSS:") rss = kb / 1024;
    if (key == "VmHWM:") peak = kb / 1024;
  }
  return {rss, peak};
}

namespace {

double max_displacement(const SimState& s, const SpringModel& m) {
  double worst = 0;
  for (int i = 0; i < m.num_points(); ++i)
    worst =
        std::max(worst, (s.x.segment<3>(3 * i) - m.rest_positions.segment<3>(3 * i)).squaredNorm());
  return std::sqrt(worst);
}

double surface_rms(const SimState& s, const SpringModel& m) {
  double sq = 0;
  for (int i = 0; i < m.surface_points; ++i)
    sq += (s.x.segment<3>(3 * i) - m.rest_positions.segment<3>(3 * i)).squaredNorm();
  return std::sqrt(sq / std::max(1, m.surface_points));
}

}  // namespace

namespace {

// The organ's centroid (for inward directions) and its extent (m), from its surface.
void organ_size(const SpringModel& model, Vec3& centroid, double& extent) {
  centroid = Vec3::Zero();
  for (int i = 0; i < model.surface_points; ++i) centroid += model.rest_positions.segment<3>(3 * i);
  centroid /= std::max(1, model.surface_points);
  extent = 0;
  for (int i = 0; i < model.surface_points; ++i)
    extent = std::max(extent, (model.rest_positions.segment<3>(3 * i) - centroid).norm());
}

// Random episodes: a tool of a random kind at a random surface point, from a seeded generator.
class EpisodeMaker {
 public:
  EpisodeMaker(const SpringModel& model, const SoakOptions& options)
      : m_model(model),
        m_o(options),
        m_rng(options.seed),
        m_pick(0, std::max(0, model.surface_points - 1)) {
    organ_size(model, m_centroid, m_extent);
  }
  // Adds the next episode's tool to `sim`, acting from now for options.active_s.
  SoakEpisode add_tool(Simulation& sim) {
    static const char* const kKinds[] = {"force", "grasp", "probe"};
    SoakEpisode ep;
    ep.kind = kKinds[m_rng() % 3];
    const Vec3 p = m_model.rest_positions.segment<3>(3 * m_pick(m_rng));
    const Vec3 inward = (m_centroid - p).normalized();
    Vec3 side = inward.cross(Vec3::UnitX());
    if (side.norm() < 0.1) side = inward.cross(Vec3::UnitY());
    side.normalize();
    const double t = sim.state().time, end = t + m_o.active_s;
    const double strength = 0.2 + 0.8 * m_unit(m_rng);  // of the largest load
    if (ep.kind[0] == 'f') {
      const auto pts = surface_points_near(m_model, p, 0.1 * m_extent + 0.005 * m_unit(m_rng));
      sim.add(
          std::make_shared<RegionForce>(pts, inward * (strength * m_o.max_force_n), t, end, 0.05));
    } else if (ep.kind[0] == 'g') {
      // Grip and pull outward and sideways, up to a tenth of the organ's size.
      Path path;
      path.times = {t, t + 0.5 * m_o.active_s};
      path.offsets = {Vec3::Zero(),
                      (-inward + (m_unit(m_rng) - 0.5) * side) * (0.1 * m_extent * strength)};
      sim.add(
          std::make_shared<Grasp>(surface_points_near(m_model, p, 0.04 * m_extent), path, t, end));
    } else {
      // A probe of a twentieth of the organ's size, from just outside to a depth of up to its
      // radius.
      const double radius = 0.05 * m_extent;
      Path path;
      path.times = {t, t + 0.5 * m_o.active_s};
      path.offsets = {p - inward * (radius + 0.002), p + inward * (radius * (strength - 1.0))};
      sim.add(std::make_shared<Probe>(path, radius, t, end));
    }
    return ep;
  }

 private:
  const SpringModel& m_model;
  const SoakOptions& m_o;
  std::mt19937_64 m_rng;
  std::uniform_real_distribution<double> m_unit{0.0, 1.0};
  std::uniform_int_distribution<int> m_pick;
  Vec3 m_centroid;
  double m_extent = 0;
};

}  // namespace

SoakReport run_soak(const SpringModel& model, const SoakOptions& options,
                    const std::function<void(long, const SoakEpisode*)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  Simulation sim(model, options.simulation);
  const double dt = options.simulation.dt;
  EpisodeMaker episodes(model, options);
  const long active_steps = std::max(1L, std::lround(options.active_s / dt));
  const long settle_steps = std::max(1L, std::lround(options.settle_s / dt));
  SoakReport report;
  const auto finite = [&] { return sim.state().x.allFinite() && sim.state().v.allFinite(); };
  long step = 0;
  while (step < options.steps) {
    SoakEpisode ep = episodes.add_tool(sim);
    long k = 0;
    for (; k < active_steps + settle_steps && step < options.steps; ++k, ++step) {
      sim.step();
      if (k < active_steps)
        ep.peak_displacement_mm =
            std::max(ep.peak_displacement_mm, 1e3 * max_displacement(sim.state(), model));
      if (k == active_steps) sim.clear_tools();  // released: no tool lingers in memory
      if ((step + 1) % 5000 == 0) {
        report.finite = report.finite && finite();
        if (progress) progress(step + 1, nullptr);
      }
    }
    sim.clear_tools();
    if (k < active_steps + settle_steps)
      break;  // cut short: its settle says nothing of the rest shape
    ep.end_step = step;
    ep.settled_rms_mm = 1e3 * surface_rms(sim.state(), model);
    ep.rss_mb = process_memory_mb().first;
    report.finite = report.finite && finite();
    report.max_settled_rms_mm = std::max(report.max_settled_rms_mm, ep.settled_rms_mm);
    report.episodes.push_back(ep);
    if (progress) progress(step, &report.episodes.back());
  }
  report.steps = step;
  report.finite = report.finite && finite();
  if (progress) progress(step, nullptr);
  report.recovered_steps = sim.recovered_steps();
  if (!report.episodes.empty()) {
    report.rss_first_mb = report.episodes.front().rss_mb;
    report.rss_last_mb = report.episodes.back().rss_mb;
  }
  report.peak_rss_mb = process_memory_mb().second;
  report.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

}  // namespace medspring
