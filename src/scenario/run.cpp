#include "scenario/run.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/error.hpp"
#include "core/progress.hpp"
#include "core/staged_output.hpp"
#include "mesh/io/vtk_polydata.hpp"
#include "mesh/self_intersection.hpp"
#include "model/model_io.hpp"
#include "model/surface_model.hpp"

namespace medspring {

namespace {

Vec3 face_normal(const Eigen::VectorXd& x, const Face& f) {
  const Vec3 a = x.segment<3>(3 * f[0]), b = x.segment<3>(3 * f[1]), c = x.segment<3>(3 * f[2]);
  return (b - a).cross(c - a);
}

// A frame's constant part (triangles, interior springs as lines) made once; each frame
// fills in the points and their displacement.
class FrameWriter {
 public:
  explicit FrameWriter(const SpringModel& m) : m_model(m) {
    m_frame.triangles = m.surface_faces;
    DataArray family{"family", 1, {}};
    for (const Spring& s : m.springs)
      if (s.family == SpringFamily::Skeleton || s.family == SpringFamily::Spoke) {
        m_frame.lines.push_back({s.points[0], s.points[1]});
        family.values.push_back(static_cast<double>(s.family));
      }
    if (!m_frame.lines.empty()) {
      // Cell data covers lines, then triangles; triangles get -1.
      family.values.resize(m_frame.lines.size() + m_frame.triangles.size(), -1.0);
      m_frame.cell_data.push_back(family);
    }
    m_frame.point_data.push_back(DataArray{"displacement_mm", 3, {}});
    m_frame.comment = "medspring frame: LPS mm";
  }
  std::string operator()(const Eigen::VectorXd& x) {
    const int n = m_model.num_points();
    m_frame.points.resize(n);
    std::vector<double>& disp = m_frame.point_data[0].values;
    disp.resize(3 * static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) {
      m_frame.points[i] = 1e3 * x.segment<3>(3 * i);
      for (int c = 0; c < 3; ++c) disp[3 * i + c] = 1e3 * (x[3 * i + c] - m_model.rest_positions[3 * i + c]);
    }
    std::ostringstream text;
    write_polydata(text, m_frame);
    return text.str();
  }

 private:
  const SpringModel& m_model;
  PolyData m_frame;
};

}  // namespace

ShapeMeter::ShapeMeter(const SpringModel& model) : m_model(model) {
  m_rest_volume_ml = signed_volume(surface_mesh_mm(model, model.rest_positions)) * 1e-3;
  for (const Face& f : model.surface_faces) m_rest_normals.push_back(face_normal(model.rest_positions, f));
}

ShapeMetrics ShapeMeter::operator()(const Eigen::VectorXd& x) const {
  const SpringModel& m = m_model;
  ShapeMetrics r;
  const TriMesh now = surface_mesh_mm(m, x);
  r.volume_ml = signed_volume(now) * 1e-3;
  r.volume_ratio = m_rest_volume_ml != 0 ? r.volume_ml / m_rest_volume_ml : 1.0;
  double sum = 0;
  for (int i = 0; i < m.surface_points; ++i) {
    const double d = 1e3 * (x.segment<3>(3 * i) - m.rest_positions.segment<3>(3 * i)).norm();
    r.max_disp_mm = std::max(r.max_disp_mm, d);
    sum += d * d;
  }
  r.rms_disp_mm = m.surface_points ? std::sqrt(sum / m.surface_points) : 0.0;
  for (size_t f = 0; f < m.surface_faces.size(); ++f)
    if (face_normal(x, m.surface_faces[f]).dot(m_rest_normals[f]) < 0) ++r.inverted_triangles;
  r.self_intersections = count_self_intersections(now);
  return r;
}

ShapeMetrics measure_shape(const SpringModel& model, const Eigen::VectorXd& x) { return ShapeMeter(model)(x); }

nlohmann::json run_scenario(const SpringModel& model, const Scenario& sc, const std::string& out_dir, const RunOptions& o) {
  if (model.surface_faces.empty()) throw InputError("model", "has no surface triangles to simulate and show");
  Simulation sim(model, sc.simulation);
  add_actions(sim, model, sc);
  const double dt = sc.simulation.dt;
  const long steps = std::lround(std::ceil(sc.duration / dt - 1e-9));
  const int frame_every = o.frame_every != 0 ? o.frame_every : std::max(1, static_cast<int>(std::lround(1.0 / 30.0 / dt)));
  const int metrics_every = o.metrics_every > 0 ? o.metrics_every : std::max(1, static_cast<int>(std::lround(0.01 / dt)));
  // The last moment a tool lets go: the recovery is timed from there.
  double last_release = 0;
  for (const Action& a : sc.actions) {
    if (a.type == Action::Type::Release) last_release = std::max(last_release, a.start);
    else if (a.end < 1e299) last_release = std::max(last_release, a.end);
  }

  StagedOutput out(out_dir);
  std::ostringstream csv;
  csv.precision(9);
  csv << "time_s,volume_ml,volume_ratio,max_disp_mm,rms_disp_mm,inverted_triangles,self_intersections,kinetic_energy_j,"
         "tool_force_n,tool_fx_n,tool_fy_n,tool_fz_n\n";
  std::ostringstream pvd;
  pvd << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n";
  int frames = 0;
  FrameWriter frame(model);
  auto write_frame = [&](double t) {
    char name[64];
    std::snprintf(name, sizeof name, "frames/frame_%05d.vtp", frames++);
    out.write(name, frame(sim.state().x));
    pvd << "<DataSet timestep=\"" << t << "\" file=\"" << name << "\"/>\n";
  };
  double min_ratio = 1, max_ratio = 1, max_disp = 0, max_force = 0, ke_max = 0;
  int max_inverted = 0, max_intersections = 0;
  double return_time = -1, final_rms = 0;
  const ShapeMeter measure(model);
  auto row = [&](double t, double ke) {
    const ShapeMetrics s = measure(sim.state().x);
    const Vec3 f = sim.tool_force();
    csv << t << ',' << s.volume_ml << ',' << s.volume_ratio << ',' << s.max_disp_mm << ',' << s.rms_disp_mm << ','
        << s.inverted_triangles << ',' << s.self_intersections << ',' << ke << ',' << f.norm() << ',' << f.x() << ','
        << f.y() << ',' << f.z() << '\n';
    min_ratio = std::min(min_ratio, s.volume_ratio);
    max_ratio = std::max(max_ratio, s.volume_ratio);
    max_disp = std::max(max_disp, s.max_disp_mm);
    max_force = std::max(max_force, f.norm());
    ke_max = std::max(ke_max, ke);
    max_inverted = std::max(max_inverted, s.inverted_triangles);
    max_intersections = std::max(max_intersections, s.self_intersections);
    final_rms = s.rms_disp_mm;
    if (t > last_release && last_release > 0) {
      if (s.rms_disp_mm < o.rest_tolerance_mm) {
        if (return_time < 0) return_time = t - last_release;
      } else {
        return_time = -1;  // it has to stay back
      }
    }
  };
  row(0, 0);
  if (frame_every > 0) write_frame(0);
  Progress progress("simulate " + sc.name, steps, o.progress);
  const auto t0 = std::chrono::steady_clock::now();
  double step_seconds = 0;
  for (long k = 1; k <= steps; ++k) {
    const auto s0 = std::chrono::steady_clock::now();
    const StepReport r = sim.step();
    step_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - s0).count();
    const double t = sim.state().time;
    if (k % metrics_every == 0 || k == steps) row(t, r.kinetic_energy);
    if (frame_every > 0 && (k % frame_every == 0 || k == steps)) write_frame(t);
    if (k % 100 == 0) progress.update(k);
  }
  progress.finish();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  pvd << "</Collection>\n</VTKFile>\n";
  if (frame_every > 0) out.write("frames.pvd", pvd.str());
  out.write("metrics.csv", csv.str());
  out.write("scenario.json", scenario_to_json(sc).dump(2) + "\n");
  nlohmann::json summary = {
      {"scenario", sc.name},
      {"points", model.num_points()},
      {"surface_points", model.surface_points},
      {"springs", springs_by_family(model)},
      {"solver", solver_name(sc.simulation.solver.kind)},
      {"iterations", sc.simulation.solver.iterations},
      {"dt_s", dt},
      {"duration_s", steps * dt},
      {"steps", steps},
      {"frames", frames},
      {"min_volume_ratio", min_ratio},
      {"max_volume_ratio", max_ratio},
      {"max_displacement_mm", max_disp},
      {"max_inverted_triangles", max_inverted},
      {"max_self_intersections", max_intersections},
      {"max_tool_force_n", max_force},
      {"max_kinetic_energy_j", ke_max},
      {"final_rms_displacement_mm", final_rms},
      {"last_release_s", last_release},
      {"return_to_rest_s", return_time >= 0 ? nlohmann::json(return_time) : nlohmann::json()},
      {"recovered_steps", sim.recovered_steps()},
      {"steps_per_second", step_seconds > 0 ? steps / step_seconds : 0.0},
      {"wall_seconds", wall}};
  out.write("summary.json", summary.dump(2) + "\n");
  out.commit();
  return summary;
}

}  // namespace medspring
