#include "medspring/scenario/run.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "medspring/core/error.hpp"
#include "medspring/core/exact_json.hpp"
#include "medspring/core/json_read.hpp"
#include "medspring/core/progress.hpp"
#include "medspring/core/staged_output.hpp"
#include "medspring/mesh/io/vtk_polydata.hpp"
#include "medspring/mesh/self_intersection.hpp"
#include "medspring/model/model_io.hpp"
#include "medspring/model/surface_model.hpp"

namespace fs = std::filesystem;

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
      if (is_interior(s.family)) {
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
      for (int c = 0; c < 3; ++c)
        disp[3 * i + c] = 1e3 * (x[3 * i + c] - m_model.rest_positions[3 * i + c]);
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
  for (const Face& f : model.surface_faces)
    m_rest_normals.push_back(face_normal(model.rest_positions, f));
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

ShapeMetrics measure_shape(const SpringModel& model, const Eigen::VectorXd& x) {
  return ShapeMeter(model)(x);
}

namespace {

constexpr const char* kCheckpointFormat = "medspring-checkpoint";
constexpr int kCheckpointVersion = 1;

std::string checksum_of(nlohmann::json doc) {
  doc.erase("checksum");
  const std::string text = doc.dump();
  return exact::hash_text(exact::fnv1a(text.data(), text.size()));
}

// What must be the same for a resumed run to be the same run: the scenario as run (the
// thread count aside: results do not depend on it) and the settings outside it.
nlohmann::json run_identity(const Scenario& sc, long steps, int frame_every, int metrics_every,
                            const RunOptions& o) {
  nlohmann::json scenario = scenario_to_json(sc);
  scenario["solver"].erase("threads");
  const SolverOptions& so = sc.simulation.solver;
  return {{"scenario", scenario},
          {"run",
           {{"steps", steps},
            {"frame_every", frame_every},
            {"metrics_every", metrics_every},
            {"rest_tolerance_mm", exact::number(o.rest_tolerance_mm)},
            {"max_halvings", sc.simulation.max_halvings},
            {"blowup_factor", exact::number(sc.simulation.blowup_factor)},
            {"solver_tolerance", exact::number(so.tolerance)},
            {"newton_tolerance", exact::number(so.newton_tolerance)},
            {"cg_iterations", so.cg_iterations},
            {"cg_tolerance", exact::number(so.cg_tolerance)}}}};
}

// The first place where `saved` and `now` differ, as "path: saved vs now".
std::string first_difference(const nlohmann::json& saved, const nlohmann::json& now,
                             const std::string& name) {
  const nlohmann::json patch = nlohmann::json::diff(saved, now);
  if (patch.empty()) return "";
  const std::string path = patch[0].value("path", std::string("/"));
  const nlohmann::json::json_pointer ptr(path);
  const std::string a = saved.contains(ptr) ? saved[ptr].dump() : "nothing";
  const std::string b = now.contains(ptr) ? now[ptr].dump() : "nothing";
  auto clip = [](std::string t) { return t.size() > 80 ? t.substr(0, 77) + "..." : t; };
  return name + path + ": " + clip(a) + " then, " + clip(b) + " now";
}

// The metric accumulators that summary.json reports, and what the run has written so far.
struct RunnerState {
  long step = 0;
  int frames = 0;
  std::string pvd_entries;  // <DataSet .../> lines
  double min_ratio = 1, max_ratio = 1, max_disp = 0, max_force = 0, ke_max = 0;
  int max_inverted = 0, max_intersections = 0;
  double return_time = -1, final_rms = 0;
  double step_seconds = 0, wall_seconds = 0;  // over all parts of the run

  nlohmann::json to_json(const std::string& csv) const {
    return {{"step", step},
            {"frames", frames},
            {"pvd_entries", pvd_entries},
            {"metrics_csv", csv},
            {"min_volume_ratio", exact::number(min_ratio)},
            {"max_volume_ratio", exact::number(max_ratio)},
            {"max_displacement_mm", exact::number(max_disp)},
            {"max_tool_force_n", exact::number(max_force)},
            {"max_kinetic_energy_j", exact::number(ke_max)},
            {"max_inverted_triangles", max_inverted},
            {"max_self_intersections", max_intersections},
            {"return_to_rest_s", exact::number(return_time)},
            {"final_rms_displacement_mm", exact::number(final_rms)},
            {"step_seconds", exact::number(step_seconds)},
            {"wall_seconds", exact::number(wall_seconds)}};
  }
  // Returns the metrics rows so far.
  std::string from_json(const nlohmann::json& j, const std::string& where, long steps) {
    if (!j.is_object()) throw InputError(where, "expected the runner's state (an object)");
    auto get = [&](const char* key) -> const nlohmann::json& {
      if (!j.contains(key)) throw InputError(where, std::string("has no \"") + key + "\"");
      return j[key];
    };
    auto whole = [&](const char* key, long hi) {
      const nlohmann::json& v = get(key);
      if (!v.is_number_integer() || v.get<long long>() < 0 || v.get<long long>() > hi)
        throw InputError(where + "." + key,
                         "expected a whole number from 0 to " + std::to_string(hi));
      return static_cast<long>(v.get<long long>());
    };
    auto text = [&](const char* key) {
      const nlohmann::json& v = get(key);
      if (!v.is_string()) throw InputError(where + "." + key, "expected a string");
      return v.get<std::string>();
    };
    auto num = [&](const char* key) { return exact::read_number(get(key), where + "." + key); };
    step = whole("step", steps);
    frames = static_cast<int>(whole("frames", steps + 1));
    pvd_entries = text("pvd_entries");
    const std::string csv = text("metrics_csv");
    min_ratio = num("min_volume_ratio");
    max_ratio = num("max_volume_ratio");
    max_disp = num("max_displacement_mm");
    max_force = num("max_tool_force_n");
    ke_max = num("max_kinetic_energy_j");
    max_inverted = static_cast<int>(whole("max_inverted_triangles", 2147483647));
    max_intersections = static_cast<int>(whole("max_self_intersections", 2147483647));
    return_time = num("return_to_rest_s");
    final_rms = num("final_rms_displacement_mm");
    step_seconds = num("step_seconds");
    wall_seconds = num("wall_seconds");
    return csv;
  }
};

std::string frame_name(int k) {
  char name[64];
  std::snprintf(name, sizeof name, "frames/frame_%05d.vtp", k);
  return name;
}

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in && !in.eof()) throw InputError(p.string(), "cannot be read");
  return text.str();
}

bool same_folder(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  return fs::equivalent(a, b, ec) && !ec;
}

}  // namespace

std::string model_fingerprint(const SpringModel& m) {
  std::uint64_t h = exact::fnv1a("medspring-model", 15);
  auto bytes = [&](const void* p, size_t n) { h = exact::fnv1a(p, n, h); };
  auto whole = [&](long long v) { bytes(&v, sizeof v); };
  auto doubles = [&](const Eigen::VectorXd& v) {
    whole(v.size());
    bytes(v.data(), sizeof(double) * static_cast<size_t>(v.size()));
  };
  doubles(m.rest_positions);
  doubles(m.mass);
  doubles(m.point_damping);
  whole(static_cast<int>(m.damper_mode));
  whole(m.surface_points);
  whole(m.clusters);
  whole(static_cast<long long>(m.surface_faces.size()));
  for (const Face& f : m.surface_faces) bytes(f.data(), sizeof f);
  whole(static_cast<long long>(m.springs.size()));
  for (const Spring& s : m.springs) {
    bytes(s.points.data(), sizeof s.points);
    bytes(s.weights.data(), sizeof s.weights);
    whole(s.count);
    bytes(s.offset.data(), 3 * sizeof(double));
    bytes(&s.rest, sizeof s.rest);
    bytes(&s.stiffness, sizeof s.stiffness);
    bytes(&s.damping, sizeof s.damping);
    whole(static_cast<int>(s.family));
    whole(s.cluster);
    bytes(s.rest_vector.data(), 3 * sizeof(double));
  }
  return exact::hash_text(h);
}

nlohmann::json read_checkpoint(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw InputError(path,
                     "no such file; expected a checkpoint.json written by `medspring simulate "
                     "--checkpoint-every`");
  const nlohmann::json doc = json::read_file(path);
  json::require_format(doc, path, kCheckpointFormat, "a medspring checkpoint", kCheckpointVersion);
  if (!doc.contains("checksum") || !doc["checksum"].is_string())
    throw InputError(path, "has no checksum; expected a whole checkpoint written by medspring");
  const std::string sum = checksum_of(doc);
  if (doc["checksum"].get<std::string>() != sum)
    throw InputError(path, "is corrupt: its contents do not match its checksum (" +
                               doc["checksum"].get<std::string>() + ", contents " + sum + ")");
  for (const char* key : {"model", "identity", "step", "simulation", "runner"})
    if (!doc.contains(key))
      throw InputError(path, std::string("has no \"") + key + "\"; expected a whole checkpoint");
  const nlohmann::json& m = doc["model"];
  const nlohmann::json& id = doc["identity"];
  if (!m.is_object() || !m.contains("fingerprint") || !m["fingerprint"].is_string() ||
      !m.contains("file") || !m["file"].is_string() || !m.contains("file_hash") ||
      !m["file_hash"].is_string())
    throw InputError(path + ": model",
                     "expected {\"file\", \"file_hash\", \"fingerprint\"} as strings");
  if (!id.is_object() || !id.contains("scenario") || !id.contains("run") || !id["run"].is_object())
    throw InputError(path + ": identity", "expected {\"scenario\", \"run\"}");
  return doc;
}

namespace {

// How the run goes: its steps, how often it writes frames, metrics rows and checkpoints, and
// where it stops; a resumed run takes the rates its checkpoint was saved with unless given.
struct RunPlan {
  long steps = 0, checkpoint_steps = 0, stop_step = 0;
  int frame_every = 0, metrics_every = 0;
  double last_release = 0;  // the last moment a tool lets go: the recovery is timed from there
  bool checkpointing = false;
};

RunPlan plan_run(const Scenario& sc, const RunOptions& o, const nlohmann::json& checkpoint) {
  RunPlan p;
  const double dt = sc.simulation.dt;
  p.checkpointing = o.checkpoint_every > 0 || !o.resume.empty() || o.stop_at > 0;
  p.steps = std::lround(std::ceil(sc.duration / dt - 1e-9));
  auto saved_setting = [&](const char* key, int given) {
    if (checkpoint.is_null() || given != 0) return given;
    const nlohmann::json& run =
        checkpoint["identity"]["run"];  // an object: read_checkpoint checked
    return run.contains(key) && run[key].is_number_integer() ? run[key].get<int>() : given;
  };
  const int frame_every = saved_setting("frame_every", o.frame_every);
  const int metrics_every = saved_setting("metrics_every", o.metrics_every);
  p.frame_every =
      frame_every != 0 ? frame_every : std::max(1, static_cast<int>(std::lround(1.0 / 30.0 / dt)));
  p.metrics_every =
      metrics_every > 0 ? metrics_every : std::max(1, static_cast<int>(std::lround(0.01 / dt)));
  for (const Action& a : sc.actions) {
    if (a.type == Action::Type::Release)
      p.last_release = std::max(p.last_release, a.start);
    else if (a.end < 1e299)
      p.last_release = std::max(p.last_release, a.end);
  }
  p.checkpoint_steps =
      o.checkpoint_every > 0 ? std::max(1L, std::lround(o.checkpoint_every / dt)) : 0;
  p.stop_step = o.stop_at > 0 ? std::max(1L, std::lround(std::ceil(o.stop_at / dt - 1e-9))) : 0;
  return p;
}

// One run of a scenario on a model into its folder: frames, metrics rows, checkpoints, and the
// summary; resumed from a checkpoint it ends as the uninterrupted run would, bit for bit.
class ScenarioRun {
 public:
  ScenarioRun(const SpringModel& model, const Scenario& sc, const std::string& out_dir,
              const RunOptions& o)
      : m_model(model),
        m_sc(sc),
        m_o(o),
        m_dir(out_dir),
        m_sim(model, sc.simulation),
        m_checkpoint(o.resume.empty() ? nlohmann::json() : read_checkpoint(o.resume)),
        m_plan(plan_run(sc, o, m_checkpoint)),
        m_out(std::make_unique<StagedOutput>(m_dir)),
        m_frame(model),
        m_measure(model),
        m_checkpoint_path(m_dir / "checkpoint.json") {
    add_actions(m_sim, model, sc);
    m_csv.precision(9);
    if (m_plan.checkpointing) {
      m_model_id = {{"file", o.model_file},
                    {"file_hash", o.model_file.empty() ? "" : exact::file_hash(o.model_file)},
                    {"fingerprint", model_fingerprint(model)}};
      m_identity = run_identity(sc, m_plan.steps, m_plan.frame_every, m_plan.metrics_every, o);
    }
  }
  nlohmann::json run();

 private:
  void check_same_run() const;
  void resume();
  void restore_frames();
  void write_frame(double t);
  void row(double t, double ke);
  void write_checkpoint();
  void commit_part(bool with_checkpoint);
  nlohmann::json summary(double dt) const;

  const SpringModel& m_model;
  const Scenario& m_sc;
  const RunOptions& m_o;
  const fs::path m_dir;
  Simulation m_sim;
  const nlohmann::json m_checkpoint;
  const RunPlan m_plan;
  nlohmann::json m_model_id, m_identity;
  RunnerState m_acc;
  std::ostringstream m_csv;
  std::unique_ptr<StagedOutput> m_out;
  FrameWriter m_frame;
  const ShapeMeter m_measure;
  const fs::path m_checkpoint_path;
};

// Resuming: the same model, scenario and settings, or it would not be the same run.
void ScenarioRun::check_same_run() const {
  const nlohmann::json& m = m_checkpoint["model"];
  const std::string saved_file = m["file"].get<std::string>(),
                    saved_hash = m["file_hash"].get<std::string>();
  const std::string shown = m_o.model_file.empty() ? std::string("this model") : m_o.model_file;
  if (!saved_hash.empty() && !m_o.model_file.empty() && saved_hash != m_model_id["file_hash"])
    throw InputError(m_o.resume, "was saved for another model file (" + saved_file + ", " +
                                     saved_hash + ") than " + shown + " (" +
                                     m_model_id["file_hash"].get<std::string>() +
                                     "); expected the model it was saved with");
  if (m["fingerprint"] != m_model_id["fingerprint"])
    throw InputError(m_o.resume, "was saved for another model (" +
                                     (saved_file.empty() ? std::string("in memory") : saved_file) +
                                     ", " + m["fingerprint"].get<std::string>() + ") than " +
                                     shown + " (" + m_model_id["fingerprint"].get<std::string>() +
                                     "); expected the model it was saved with");
  std::string diff =
      first_difference(m_checkpoint["identity"]["scenario"], m_identity["scenario"], "scenario");
  if (diff.empty())
    diff = first_difference(m_checkpoint["identity"]["run"], m_identity["run"], "run");
  if (!diff.empty())
    throw InputError(m_o.resume, "was saved for another scenario or run settings (" + diff +
                                     "); expected the scenario and options it was saved with");
}

// The frames before the checkpoint: in the output folder, or else beside the checkpoint.
void ScenarioRun::restore_frames() {
  const fs::path saved_dir = fs::path(m_o.resume).parent_path().empty()
                                 ? fs::path(".")
                                 : fs::path(m_o.resume).parent_path();
  const bool elsewhere = !same_folder(saved_dir, m_dir);
  for (int f = 0; m_plan.frame_every > 0 && f < m_acc.frames; ++f) {
    const std::string name = frame_name(f);
    std::error_code ec;
    if (fs::is_regular_file(m_dir / name, ec)) continue;
    if (elsewhere && fs::is_regular_file(saved_dir / name, ec)) {
      m_out->write(name, read_bytes(saved_dir / name));
      continue;
    }
    throw InputError((m_dir / name).string(),
                     "is missing; expected the frames written before the checkpoint " + m_o.resume +
                         " in the output folder" + (elsewhere ? " or beside the checkpoint" : ""));
  }
}

void ScenarioRun::resume() {
  check_same_run();
  const std::string saved_csv =
      m_acc.from_json(m_checkpoint["runner"], m_o.resume + ": runner", m_plan.steps);
  if (!m_checkpoint["step"].is_number_integer() ||
      m_checkpoint["step"].get<long long>() != m_acc.step)
    throw InputError(m_o.resume + ": step", "does not match runner.step");
  m_sim.restore_state(m_checkpoint["simulation"], m_o.resume + ": simulation");
  m_csv.str(saved_csv);
  m_csv.seekp(0, std::ios::end);
  restore_frames();
}

void ScenarioRun::write_frame(double t) {
  const std::string name = frame_name(m_acc.frames++);
  m_out->write(name, m_frame(m_sim.state().x));
  std::ostringstream entry;
  entry << "<DataSet timestep=\"" << t << "\" file=\"" << name << "\"/>\n";
  m_acc.pvd_entries += entry.str();
}

void ScenarioRun::row(double t, double ke) {
  const ShapeMetrics s = m_measure(m_sim.state().x);
  const Vec3 f = m_sim.tool_force();
  m_csv << t << ',' << s.volume_ml << ',' << s.volume_ratio << ',' << s.max_disp_mm << ','
        << s.rms_disp_mm << ',' << s.inverted_triangles << ',' << s.self_intersections << ',' << ke
        << ',' << f.norm() << ',' << f.x() << ',' << f.y() << ',' << f.z() << '\n';
  RunnerState& a = m_acc;
  a.min_ratio = std::min(a.min_ratio, s.volume_ratio);
  a.max_ratio = std::max(a.max_ratio, s.volume_ratio);
  a.max_disp = std::max(a.max_disp, s.max_disp_mm);
  a.max_force = std::max(a.max_force, f.norm());
  a.ke_max = std::max(a.ke_max, ke);
  a.max_inverted = std::max(a.max_inverted, s.inverted_triangles);
  a.max_intersections = std::max(a.max_intersections, s.self_intersections);
  a.final_rms = s.rms_disp_mm;
  if (t > m_plan.last_release && m_plan.last_release > 0) {
    if (s.rms_disp_mm < m_o.rest_tolerance_mm) {
      if (a.return_time < 0) a.return_time = t - m_plan.last_release;
    } else {
      a.return_time = -1;  // it has to stay back
    }
  }
}

void ScenarioRun::write_checkpoint() {
  nlohmann::json doc = {{"format", kCheckpointFormat},
                        {"version", kCheckpointVersion},
                        {"model", m_model_id},
                        {"identity", m_identity},
                        {"step", m_acc.step},
                        {"time_s", m_sim.state().time},
                        {"simulation", m_sim.save_state()},
                        {"runner", m_acc.to_json(m_csv.str())}};
  doc["checksum"] = checksum_of(doc);
  write_file_atomic(m_checkpoint_path, doc.dump(1) + "\n");
}

// Commits what the run has written so far, whole, and then the state that goes on from it.
void ScenarioRun::commit_part(bool with_checkpoint) {
  if (m_plan.frame_every > 0)
    m_out->write(
        "frames.pvd",
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n" +
            m_acc.pvd_entries + "</Collection>\n</VTKFile>\n");
  m_out->write("metrics.csv", m_csv.str());
  m_out->write("scenario.json", scenario_to_json(m_sc).dump(2) + "\n");
  m_out->commit();
  if (with_checkpoint) write_checkpoint();
  m_out = std::make_unique<StagedOutput>(m_dir);
}

nlohmann::json ScenarioRun::summary(double dt) const {
  const RunnerState& a = m_acc;
  return {
      {"scenario", m_sc.name},
      {"points", m_model.num_points()},
      {"surface_points", m_model.surface_points},
      {"springs", springs_by_family(m_model)},
      {"solver", solver_name(m_sc.simulation.solver.kind)},
      {"iterations", m_sc.simulation.solver.iterations},
      {"dt_s", dt},
      {"duration_s", m_plan.steps * dt},
      {"steps", m_plan.steps},
      {"frames", a.frames},
      {"min_volume_ratio", a.min_ratio},
      {"max_volume_ratio", a.max_ratio},
      {"max_displacement_mm", a.max_disp},
      {"max_inverted_triangles", a.max_inverted},
      {"max_self_intersections", a.max_intersections},
      {"max_tool_force_n", a.max_force},
      {"max_kinetic_energy_j", a.ke_max},
      {"final_rms_displacement_mm", a.final_rms},
      {"last_release_s", m_plan.last_release},
      {"return_to_rest_s", a.return_time >= 0 ? nlohmann::json(a.return_time) : nlohmann::json()},
      {"recovered_steps", m_sim.recovered_steps()},
      {"steps_per_second", a.step_seconds > 0 ? m_plan.steps / a.step_seconds : 0.0},
      {"wall_seconds", a.wall_seconds}};
}

nlohmann::json ScenarioRun::run() {
  if (!m_checkpoint.is_null()) {
    resume();
  } else {
    m_csv << "time_s,volume_ml,volume_ratio,max_disp_mm,rms_disp_mm,inverted_triangles,self_"
             "intersections,"
             "kinetic_energy_j,tool_force_n,tool_fx_n,tool_fy_n,tool_fz_n\n";
    row(0, 0);
    if (m_plan.frame_every > 0) write_frame(0);
  }
  Progress progress("simulate " + m_sc.name, m_plan.steps, m_o.progress);
  const auto t0 = std::chrono::steady_clock::now();
  const double wall_before = m_acc.wall_seconds;
  auto wall_now = [&] {
    return wall_before +
           std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  const long steps = m_plan.steps;
  for (long k = m_acc.step + 1; k <= steps; ++k) {
    const auto s0 = std::chrono::steady_clock::now();
    const StepReport r = m_sim.step();
    m_acc.step_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - s0).count();
    m_acc.step = k;
    const double t = m_sim.state().time;
    if (k % m_plan.metrics_every == 0 || k == steps) row(t, r.kinetic_energy);
    if (m_plan.frame_every > 0 && (k % m_plan.frame_every == 0 || k == steps)) write_frame(t);
    if (k % 100 == 0) progress.update(k);
    if (k < steps && ((m_plan.checkpoint_steps > 0 && k % m_plan.checkpoint_steps == 0) ||
                      k == m_plan.stop_step)) {
      m_acc.wall_seconds = wall_now();
      commit_part(true);
      if (k == m_plan.stop_step) {
        progress.finish("stopped at a checkpoint");
        return {{"stopped_at_s", t}, {"step", k}, {"checkpoint", m_checkpoint_path.string()}};
      }
    }
  }
  progress.finish();
  m_acc.wall_seconds = wall_now();
  const nlohmann::json s = summary(m_sc.simulation.dt);
  m_out->write("summary.json", s.dump(2) + "\n");
  commit_part(m_plan.checkpointing);
  return s;
}

}  // namespace

nlohmann::json run_scenario(const SpringModel& model, const Scenario& sc,
                            const std::string& out_dir, const RunOptions& o) {
  if (model.surface_faces.empty())
    throw InputError("model", "has no surface triangles to simulate and show");
  if (!(o.checkpoint_every >= 0) || !std::isfinite(o.checkpoint_every))
    throw InputError("--checkpoint-every", "expected a positive simulated time in seconds");
  if (!(o.stop_at >= 0) || !std::isfinite(o.stop_at))
    throw InputError("--stop-at", "expected a positive simulated time in seconds");
  return ScenarioRun(model, sc, out_dir, o).run();
}

}  // namespace medspring
