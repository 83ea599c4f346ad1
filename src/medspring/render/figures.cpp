#include "medspring/render/figures.hpp"

#include <algorithm>
#include <cmath>

#include "medspring/core/error.hpp"
#include "medspring/interact/simulation.hpp"

namespace medspring {

namespace {

const Vec3 kTissue(0.84, 0.56, 0.46);
const Vec3 kMoved(0.15, 0.35, 0.95);
const Vec3 kSkeleton(0.1, 0.15, 0.55);
const Vec3 kSpoke(0.35, 0.6, 0.8);

std::vector<Vec3> points_mm(const Eigen::VectorXd& x, int from, int to) {
  std::vector<Vec3> out;
  for (int i = from; i < to; ++i) out.push_back(1e3 * x.segment<3>(3 * i));
  return out;
}

SceneSurface surface_of(const SpringModel& m, const Eigen::VectorXd& x) {
  SceneSurface s;
  s.vertices = points_mm(x, 0, m.surface_points);
  s.faces = m.surface_faces;
  s.color = kTissue;
  return s;
}

}  // namespace

void add_interior(Scene& scene, const SpringModel& m, const Eigen::VectorXd& x) {
  SceneLines skeleton, spokes;
  skeleton.color = kSkeleton;
  skeleton.on_top = true;
  spokes.color = kSpoke;
  for (const Spring& s : m.springs) {
    if (s.count != 2) continue;
    SceneLines* into = s.family == SpringFamily::Skeleton ? &skeleton
                       : s.family == SpringFamily::Tie    ? &spokes
                                                          : nullptr;
    if (!into) continue;
    into->points.push_back(1e3 * x.segment<3>(3 * s.points[0]));
    into->points.push_back(1e3 * x.segment<3>(3 * s.points[1]));
  }
  scene.lines.push_back(spokes);
  scene.lines.push_back(skeleton);
  ScenePoints atoms;
  atoms.points = points_mm(x, m.surface_points, m.num_points());
  atoms.color = Vec3(0.05, 0.05, 0.2);
  atoms.size_px = 7.0f;
  atoms.on_top = true;
  scene.points.push_back(atoms);
}

SceneSurface displaced_surface(const SpringModel& m, const Eigen::VectorXd& x, double full_scale) {
  SceneSurface s = surface_of(m, x);
  for (int i = 0; i < m.surface_points; ++i) {
    const double u = (x.segment<3>(3 * i) - m.rest_positions.segment<3>(3 * i)).norm();
    const double t = full_scale > 0 ? std::min(1.0, u / full_scale) : 0.0;
    s.colors.push_back((1 - t) * kTissue + t * kMoved);
  }
  return s;
}

Camera figure_camera(const std::vector<std::vector<Vec3>>& sets, const FigureOptions& o, int width,
                     int height) {
  Vec3 lo = Vec3::Constant(1e300), hi = -lo;
  for (const auto& set : sets)
    for (const Vec3& p : set) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  if (lo.x() > hi.x()) lo = hi = Vec3::Zero();
  return fit_camera(lo, hi, o.view_dir, o.up, static_cast<double>(width) / height);
}

ScenarioFrames scenario_frames(const SpringModel& model, const Scenario& scenario,
                               const std::vector<double>& times) {
  ScenarioFrames f;
  Simulation sim(model, scenario.simulation);
  add_actions(sim, model, scenario);
  const double dt = scenario.simulation.dt;
  long step = 0;
  for (double t : times) {
    if (!(t >= 0 && t <= scenario.duration + 1e-9))
      throw InputError(
          "--time " + std::to_string(t),
          "is outside the scenario (0 to " + std::to_string(scenario.duration) + " s)");
    const long target = std::lround(t / dt);
    if (target < step) throw InputError("--time", "expected times in ascending order");
    for (; step < target; ++step) sim.step();
    f.times.push_back(t);
    f.positions.push_back(sim.state().x);
  }
  return f;
}

RgbImage model_figure(OffscreenRenderer& r, const SpringModel& m, const FigureOptions& o) {
  const Eigen::VectorXd& x = m.rest_positions;
  const Camera cam = figure_camera({points_mm(x, 0, m.num_points())}, o, r.width(), r.height());
  Scene surface;
  surface.surfaces.push_back(surface_of(m, x));
  Scene interior;
  SceneSurface faint = surface_of(m, x);
  faint.alpha = 0.12f;
  interior.surfaces.push_back(faint);
  add_interior(interior, m, x);
  Scene hybrid;
  SceneSurface half = surface_of(m, x);
  half.alpha = 0.5f;
  hybrid.surfaces.push_back(half);
  add_interior(hybrid, m, x);
  return hstack({r.render(surface, cam), r.render(interior, cam), r.render(hybrid, cam)}, 4, 255);
}

RgbImage frames_figure(OffscreenRenderer& r, const std::vector<FramePanel>& frames,
                       const FigureOptions& o) {
  std::vector<std::vector<Vec3>> sets;
  double largest = 0;
  for (const FramePanel& f : frames) {
    const SpringModel& m = *f.model;
    sets.push_back(points_mm(f.x, 0, m.surface_points));
    for (int i = 0; i < m.surface_points; ++i)
      largest =
          std::max(largest, (f.x.segment<3>(3 * i) - m.rest_positions.segment<3>(3 * i)).norm());
  }
  const Camera cam = figure_camera(sets, o, r.width(), r.height());
  std::vector<RgbImage> panels;
  for (const FramePanel& f : frames) {
    const SpringModel& m = *f.model;
    Scene scene;
    const SceneSurface s = displaced_surface(m, f.x, largest);
    scene.surfaces.push_back(s);
    panels.push_back(r.render(scene, cam));
  }
  return hstack(panels, 4, 255);
}

RgbImage surfaces_figure(OffscreenRenderer& r, const std::vector<TriMesh>& surfaces,
                         const FigureOptions& o) {
  std::vector<std::vector<Vec3>> sets;
  for (const TriMesh& s : surfaces) sets.push_back(s.vertices);
  const Camera cam = figure_camera(sets, o, r.width(), r.height());
  std::vector<RgbImage> panels;
  for (const TriMesh& mesh : surfaces) {
    Scene scene;
    SceneSurface s;
    s.vertices = mesh.vertices;
    s.faces = mesh.faces;
    scene.surfaces.push_back(s);
    SceneSurface edges = s;
    edges.wireframe = true;
    edges.color = Vec3(0.35, 0.2, 0.15);
    edges.alpha = 0.35f;
    scene.surfaces.push_back(edges);
    panels.push_back(r.render(scene, cam));
  }
  return hstack(panels, 4, 255);
}

}  // namespace medspring
