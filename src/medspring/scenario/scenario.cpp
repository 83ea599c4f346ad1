#include "medspring/scenario/scenario.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <filesystem>

#include "medspring/core/error.hpp"
#include "medspring/core/json_read.hpp"
#include "medspring/core/log.hpp"

namespace medspring {

using json::field;
using json::read_number;
using json::read_vec;
using json::vec;

Vec3 pole_direction(const std::string& pole, const std::string& where) {
  // LPS: +x left, +y posterior, +z superior.
  if (pole == "superior") return Vec3::UnitZ();
  if (pole == "inferior") return -Vec3::UnitZ();
  if (pole == "left") return Vec3::UnitX();
  if (pole == "right") return -Vec3::UnitX();
  if (pole == "posterior") return Vec3::UnitY();
  if (pole == "anterior") return -Vec3::UnitY();
  throw InputError(where,
                   "unknown pole \"" + pole +
                       "\"; expected superior, inferior, left, right, anterior or posterior");
}

namespace {

// The surface point farthest along `dir` (rest positions, mm).
Vec3 extreme_point_mm(const SpringModel& m, const Vec3& dir) {
  return 1e3 * m.rest_positions.segment<3>(3 * extreme_surface_point(m, dir));
}

// j as an int when it is a whole number in [lo, hi]: get<int>() alone wraps 4294967297 to 1.
bool whole_in(const nlohmann::json& j, long long lo, long long hi, int& out) {
  if (!j.is_number_integer()) return false;
  if (j.is_number_unsigned() ? j.get<std::uint64_t>() > static_cast<std::uint64_t>(hi)
                             : j.get<long long>() < lo || j.get<long long>() > hi)
    return false;
  out = static_cast<int>(j.get<long long>());
  return true;
}

double read_time(const nlohmann::json& j, const char* key, const std::string& where,
                 double fallback) {
  if (!j.contains(key)) return fallback;
  const double t = read_number(j[key], where + "." + key);
  if (t < 0)
    throw InputError(where + "." + key,
                     "is negative (" + j[key].dump() + "); expected a time >= 0 s");
  return t;
}

Region read_region(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw InputError(where, "expected an object with center_mm, pole or points");
  Region r;
  if (j.contains("radius_mm")) {
    r.radius_mm = read_number(j["radius_mm"], where + ".radius_mm");
    if (r.radius_mm < 0)
      throw InputError(where + ".radius_mm", "is negative; expected a radius >= 0 mm");
  }
  if (j.contains("falloff")) {
    const nlohmann::json& f = j["falloff"];
    if (!f.is_string() || (f != "smooth" && f != "plateau" && f != "none"))
      throw InputError(where + ".falloff", "expected \"smooth\", \"plateau\" or \"none\"");
    r.falloff = f == "smooth"    ? Region::Falloff::Smooth
                : f == "plateau" ? Region::Falloff::Plateau
                                 : Region::Falloff::None;
  }
  if (j.contains("center_mm")) {
    r.kind = Region::Kind::Sphere;
    r.center_mm = read_vec(j["center_mm"], where + ".center_mm");
  } else if (j.contains("pole")) {
    r.kind = Region::Kind::Pole;
    if (!j["pole"].is_string())
      throw InputError(where + ".pole", "expected a name such as \"superior\"");
    r.pole = j["pole"].get<std::string>();
    pole_direction(r.pole, where + ".pole");
  } else if (j.contains("points")) {
    r.kind = Region::Kind::Points;
    if (!j["points"].is_array())
      throw InputError(where + ".points", "expected an array of surface point ids");
    for (const auto& p : j["points"]) {
      int id = 0;
      if (!whole_in(p, INT_MIN, INT_MAX, id))
        throw InputError(where + ".points", "expected whole numbers (surface point ids)");
      r.points.push_back(id);
    }
  } else {
    throw InputError(where, "expected \"center_mm\", \"pole\" or \"points\"");
  }
  return r;
}

const char* falloff_name(Region::Falloff f) {
  switch (f) {
    case Region::Falloff::Smooth:
      return "smooth";
    case Region::Falloff::Plateau:
      return "plateau";
    case Region::Falloff::None:
      return "none";
  }
  return "";
}

double falloff_weight(Region::Falloff f, double u) {
  const auto bump = [](double s) { return (1 - s * s) * (1 - s * s); };
  switch (f) {
    case Region::Falloff::Smooth:
      return bump(u);
    case Region::Falloff::Plateau:
      return u <= 0.5 ? 1.0 : bump(2 * u - 1);
    case Region::Falloff::None:
      return 1.0;
  }
  return 1.0;
}

nlohmann::json region_to_json(const Region& r) {
  switch (r.kind) {
    case Region::Kind::Sphere:
      return {{"center_mm", vec(r.center_mm)},
              {"radius_mm", r.radius_mm},
              {"falloff", falloff_name(r.falloff)}};
    case Region::Kind::Pole:
      return {{"pole", r.pole}, {"radius_mm", r.radius_mm}, {"falloff", falloff_name(r.falloff)}};
    case Region::Kind::Points:
      return {{"points", r.points}};
  }
  return {};
}

void read_path(const nlohmann::json& j, const char* key, const std::string& where, Action& a) {
  const nlohmann::json& path = field(j, "path", where);
  if (!path.is_array() || path.empty())
    throw InputError(where + ".path", "expected a non-empty array of keyframes");
  for (size_t k = 0; k < path.size(); ++k) {
    const std::string kw = where + ".path[" + std::to_string(k) + "]";
    const double t = read_time(path[k], "t_s", kw, -1);
    if (t < 0) throw InputError(kw, "has no \"t_s\"");
    if (!a.path_t.empty() && t < a.path_t.back())
      throw InputError(kw + ".t_s", "goes back in time; expected ascending keyframes");
    a.path_t.push_back(t);
    a.path_mm.push_back(read_vec(field(path[k], key, kw), kw + "." + key));
  }
}

}  // namespace

namespace {

void read_solver(const nlohmann::json& sv, const std::string& sw, SimulationOptions& sim) {
  if (!sv.is_object()) throw InputError(sw, "expected an object");
  if (sv.contains("kind")) {
    if (!sv["kind"].is_string())
      throw InputError(sw + ".kind", "expected symplectic, implicit or projective");
    sim.solver.kind = parse_solver(sv["kind"].get<std::string>(), sw + ".kind");
  }
  if (sv.contains("global_step")) {
    if (!sv["global_step"].is_string())
      throw InputError(sw + ".global_step", "expected auto, direct or chebyshev");
    sim.solver.global_step =
        parse_global_step(sv["global_step"].get<std::string>(), sw + ".global_step");
  }
  if (sv.contains("iterations") && !whole_in(sv["iterations"], 1, INT_MAX, sim.solver.iterations))
    throw InputError(sw + ".iterations", "expected a whole number >= 1");
  if (sv.contains("tolerance"))
    sim.solver.tolerance =
        require_tolerance(read_number(sv["tolerance"], sw + ".tolerance"), sw + ".tolerance");
  if (sv.contains("threads") && !whole_in(sv["threads"], 0, INT_MAX, sim.solver.threads))
    throw InputError(sw + ".threads", "expected a whole number >= 0 (0: the solver chooses)");
  if (sv.contains("dt_s")) {
    sim.dt = read_number(sv["dt_s"], sw + ".dt_s");
    if (!(sim.dt > 0)) throw InputError(sw + ".dt_s", "expected a positive time step in seconds");
  }
}

// A release's grasp: `of`, or the last grasp before it.
void read_release(const nlohmann::json& j, const std::string& aw,
                  const std::vector<Action>& earlier, Action& a) {
  a.type = Action::Type::Release;
  a.start = read_time(j, "at_s", aw, -1);
  if (a.start < 0) throw InputError(aw, "has no \"at_s\"");
  if (j.contains("of")) {
    if (!whole_in(j["of"], 0, INT_MAX, a.of))
      throw InputError(aw + ".of", "expected the index of a grasp action");
  } else {
    for (int p = static_cast<int>(earlier.size()) - 1; p >= 0 && a.of < 0; --p)
      if (earlier[p].type == Action::Type::Grasp) a.of = p;
  }
  if (a.of < 0 || a.of >= static_cast<int>(earlier.size()) ||
      earlier[a.of].type != Action::Type::Grasp)
    throw InputError(aw, "releases no grasp; expected \"of\" to name an earlier grasp action");
}

Action read_action(const nlohmann::json& j, const std::string& aw,
                   const std::vector<Action>& earlier) {
  const nlohmann::json& type = field(j, "type", aw);
  const std::string t = type.is_string() ? type.get<std::string>() : type.dump();
  Action a;
  if (t == "force") {
    a.type = Action::Type::Force;
    a.region = read_region(field(j, "region", aw), aw + ".region");
    a.force_n = read_vec(field(j, "force_n", aw), aw + ".force_n");
    a.start = read_time(j, "start_s", aw, 0);
    a.end = read_time(j, "end_s", aw, 1e300);
    a.ramp = read_time(j, "ramp_s", aw, 0);
  } else if (t == "grasp" || t == "nip") {  // "nip": the paper's word, the older name
    a.type = Action::Type::Grasp;
    a.region = read_region(field(j, "region", aw), aw + ".region");
    a.start = read_time(j, "start_s", aw, 0);
    a.end = read_time(j, "release_s", aw, 1e300);
    read_path(j, "offset_mm", aw, a);
  } else if (t == "release") {
    read_release(j, aw, earlier, a);
  } else if (t == "probe") {
    a.type = Action::Type::Probe;
    a.radius_mm = read_number(field(j, "radius_mm", aw), aw + ".radius_mm");
    if (!(a.radius_mm > 0)) throw InputError(aw + ".radius_mm", "expected a positive radius in mm");
    a.start = read_time(j, "start_s", aw, 0);
    a.end = read_time(j, "end_s", aw, 1e300);
    read_path(j, "center_mm", aw, a);
  } else {
    throw InputError(aw + ".type",
                     "unknown action \"" + t + "\"; expected force, grasp, release or probe");
  }
  if (a.type != Action::Type::Release && a.end < a.start)
    throw InputError(aw, "ends before it starts");
  return a;
}

}  // namespace

Scenario scenario_from_json(const nlohmann::json& doc, const std::string& name) {
  json::require_format(doc, name, "medspring-scenario", "a scenario");
  Scenario s;
  s.name = json::read_string(doc, "name", name + ":", std::filesystem::path(name).stem().string());
  s.duration = read_number(field(doc, "duration_s", name), name + ": duration_s");
  if (!(s.duration > 0))
    throw InputError(name + ": duration_s", "expected a positive duration in seconds");
  if (doc.contains("solver")) read_solver(doc["solver"], name + ": solver", s.simulation);
  if (doc.contains("gravity")) s.simulation.gravity = read_vec(doc["gravity"], name + ": gravity");
  const nlohmann::json& actions = field(doc, "actions", name);
  if (!actions.is_array()) throw InputError(name + ": actions", "expected an array");
  for (size_t k = 0; k < actions.size(); ++k)
    s.actions.push_back(
        read_action(actions[k], name + ": actions[" + std::to_string(k) + "]", s.actions));
  return s;
}

nlohmann::json scenario_to_json(const Scenario& s) {
  nlohmann::json actions = nlohmann::json::array();
  for (const Action& a : s.actions) {
    nlohmann::json j;
    nlohmann::json path = nlohmann::json::array();
    for (size_t k = 0; k < a.path_t.size(); ++k)
      path.push_back(
          {{"t_s", a.path_t[k]},
           {a.type == Action::Type::Probe ? "center_mm" : "offset_mm", vec(a.path_mm[k])}});
    switch (a.type) {
      case Action::Type::Force:
        j = {{"type", "force"},
             {"region", region_to_json(a.region)},
             {"force_n", vec(a.force_n)},
             {"start_s", a.start},
             {"ramp_s", a.ramp}};
        if (a.end < 1e299) j["end_s"] = a.end;
        break;
      case Action::Type::Grasp:
        j = {{"type", "grasp"},
             {"region", region_to_json(a.region)},
             {"start_s", a.start},
             {"path", path}};
        if (a.end < 1e299) j["release_s"] = a.end;
        break;
      case Action::Type::Release:
        j = {{"type", "release"}, {"at_s", a.start}, {"of", a.of}};
        break;
      case Action::Type::Probe:
        j = {{"type", "probe"}, {"radius_mm", a.radius_mm}, {"start_s", a.start}, {"path", path}};
        if (a.end < 1e299) j["end_s"] = a.end;
        break;
    }
    actions.push_back(j);
  }
  nlohmann::json doc = {{"format", "medspring-scenario"},
                        {"version", 1},
                        {"name", s.name},
                        {"duration_s", s.duration},
                        {"solver",
                         {{"kind", solver_name(s.simulation.solver.kind)},
                          {"global_step", global_step_name(s.simulation.solver.global_step)},
                          {"iterations", s.simulation.solver.iterations},
                          {"tolerance", s.simulation.solver.tolerance},
                          {"dt_s", s.simulation.dt},
                          {"threads", s.simulation.solver.threads}}},
                        {"actions", actions}};
  if (s.simulation.gravity != Vec3::Zero()) doc["gravity"] = vec(s.simulation.gravity);
  return doc;
}

Vec3 region_center_mm(const SpringModel& m, const Region& r, const std::string& where) {
  return r.kind == Region::Kind::Pole ? extreme_point_mm(m, pole_direction(r.pole, where))
                                      : r.center_mm;
}

std::vector<int> select_region(const SpringModel& m, const Region& r, const std::string& where,
                               std::vector<double>* falloff) {
  if (falloff) falloff->clear();
  if (r.kind == Region::Kind::Points) {
    if (r.points.empty())
      throw InputError(where, "selects no point; expected at least one surface point id");
    for (int p : r.points)
      if (p < 0 || p >= m.surface_points)
        throw InputError(where, "point " + std::to_string(p) + " is not one of the " +
                                    std::to_string(m.surface_points) + " surface points");
    std::vector<int> out = r.points;
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    if (falloff) falloff->assign(out.size(), 1.0);
    return out;
  }
  const Vec3 c = region_center_mm(m, r, where);
  std::vector<int> out;
  double nearest = 1e300;
  for (int i = 0; i < m.surface_points; ++i) {
    const double d = (1e3 * m.rest_positions.segment<3>(3 * i) - c).norm();
    nearest = std::min(nearest, d);
    if (d <= r.radius_mm) {
      out.push_back(i);
      if (falloff) {
        const double u = r.radius_mm > 0 ? d / r.radius_mm : 0.0;
        // Points right at the edge keep a little weight, so a region of a few points still pushes.
        falloff->push_back(std::max(1e-3, falloff_weight(r.falloff, u)));
      }
    }
  }
  if (out.empty())
    throw InputError(where, "selects no surface point: none within " + std::to_string(r.radius_mm) +
                                " mm of the centre (the nearest is " + std::to_string(nearest) +
                                " mm away)");
  return out;
}

void add_actions(Simulation& sim, const SpringModel& m, const Scenario& s) {
  std::vector<double> release(s.actions.size(), 1e300);
  for (size_t k = 0; k < s.actions.size(); ++k) release[k] = s.actions[k].end;
  for (const Action& a : s.actions)
    if (a.type == Action::Type::Release) release[a.of] = std::min(release[a.of], a.start);
  for (size_t k = 0; k < s.actions.size(); ++k) {
    const Action& a = s.actions[k];
    const std::string where = "scenario " + s.name + ": actions[" + std::to_string(k) + "].region";
    Path path;
    path.times = a.path_t;
    for (const Vec3& p : a.path_mm) path.offsets.push_back(1e-3 * p);
    switch (a.type) {
      case Action::Type::Force: {
        std::vector<double> weights;
        std::vector<int> pts = select_region(m, a.region, where, &weights);
        sim.add(std::make_shared<RegionForce>(std::move(pts), a.force_n, a.start, a.end, a.ramp,
                                              std::move(weights)));
        break;
      }
      case Action::Type::Grasp:
        sim.add(
            std::make_shared<Grasp>(select_region(m, a.region, where), path, a.start, release[k]));
        break;
      case Action::Type::Probe:
        sim.add(std::make_shared<Probe>(path, 1e-3 * a.radius_mm, a.start, a.end));
        break;
      case Action::Type::Release:
        break;
    }
  }
}

const std::vector<std::string>& preset_names() {
  static const std::vector<std::string> kNames = {"global-force", "grasp", "release", "probe"};
  return kNames;
}

std::string preset_name(const std::string& name) {
  if (name == "nip") return "grasp";
  if (name == "poke") return "probe";
  return name;
}

namespace {

// The global force's sizing: at most this many trial pushes, stopping within this fraction of
// the wanted push (each trial is a quasi-static run of the whole model).
constexpr int kPushTrials = 8;
constexpr double kPushTolerance = 0.05;

// Mean displacement (m) along `dir` of `points` after a quasi-static push with `force`.
double settled_push(const SpringModel& m, const std::vector<int>& points,
                    const std::vector<double>& weights, const Vec3& force, const Vec3& dir) {
  const Eigen::VectorXd x = settle_under_force(m, points, weights, force);
  // The push is where it is strongest: the region's centre, weighted as the force is.
  double d = 0, w = 0;
  for (size_t k = 0; k < points.size(); ++k) {
    const int i = points[k];
    d += weights[k] * (x.segment<3>(3 * i) - m.rest_positions.segment<3>(3 * i)).dot(dir);
    w += weights[k];
  }
  return d / w;
}

}  // namespace

namespace {

// The force (N, pushing down) that pushes `pts` down by `target` (m) in this model: secant steps
// on log force against log displacement from quasi-static trial runs, kept inside the bracket
// the trials so far have found (bisecting it when a secant step leaves it: a stiff interior can
// buckle, so the response may jump); the best trial wins. `reached` gets its push (m).
double size_push(const SpringModel& m, const std::vector<int>& pts,
                 const std::vector<double>& weights, double target, double& reached) {
  auto trial = [&](double force) {
    const double push = settled_push(m, pts, weights, Vec3(0, 0, -force), -Vec3::UnitZ());
    logger().debug("global-force preset: trial {:.4g} N pushes {:.2f} mm (want {:.2f})", force,
                   1e3 * push, 1e3 * target);
    return push;
  };
  double f = 1.0, d = trial(f);
  double lo = 0, hi = 1e300;  // forces known to push too little / too much
  double f_prev = 0, d_prev = 0, best_f = f, best_d = d;
  for (int it = 0; it < kPushTrials && d > 0 && std::abs(d / target - 1) > kPushTolerance; ++it) {
    (d < target ? lo : hi) = f;
    double slope = 1.0;  // linear response unless two trials say otherwise
    if (f_prev > 0 && d_prev > 0 && std::abs(std::log(f / f_prev)) > 1e-6)
      slope = std::clamp(std::log(d / d_prev) / std::log(f / f_prev), 0.2, 5.0);
    f_prev = f;
    d_prev = d;
    f *= std::exp(std::log(target / d) / slope);
    if (lo > 0 && hi < 1e300 && (f <= lo || f >= hi)) f = std::sqrt(lo * hi);
    d = trial(f);
    if (std::abs(std::log(d / target)) < std::abs(std::log(best_d / target))) {
      best_f = f;
      best_d = d;
    }
  }
  reached = best_d;
  return best_f;
}

// Figure 7 B: a large force on the top pushes the whole organ down; released at 1.5 s. The
// load is spread evenly over the top (a palm, not a fingertip), fading only at its rim.
void add_global_force(Scenario& s, const SpringModel& m, const Vec3& extent,
                      double global_fraction) {
  Action a;
  a.type = Action::Type::Force;
  a.region.kind = Region::Kind::Pole;
  a.region.falloff = Region::Falloff::Plateau;
  a.region.pole = "superior";
  a.region.radius_mm = 0.3 * extent.maxCoeff();
  a.start = 0;
  a.ramp = 0.5;
  a.end = 1.5;
  s.duration = 4.0;
  if (global_fraction <= 0) {  // the caller sizes it
    a.force_n = Vec3(0, 0, -1);
    s.actions.push_back(a);
    return;
  }
  std::vector<double> weights;
  const std::vector<int> pts = select_region(m, a.region, "global-force preset", &weights);
  double pushed = 0;
  const double f = size_push(m, pts, weights, global_fraction * 1e-3 * extent.z(), pushed);
  logger().info(
      "global-force preset: {:.3g} N on {} points pushes the top {:.1f} mm (height {:.1f} mm)", f,
      pts.size(), 1e3 * pushed, extent.z());
  a.force_n = Vec3(0, 0, -f);
  s.actions.push_back(a);
}

// Figure 7 C and D: forceps grasp the front of the organ and pull it 15 mm out; "release" lets
// go at 1.0 s and watches it recover.
void add_grasp(Scenario& s, bool release) {
  Action a;
  a.type = Action::Type::Grasp;
  a.region.kind = Region::Kind::Pole;
  a.region.pole = "anterior";
  a.region.radius_mm = 4.0;
  a.start = 0.05;
  a.path_t = {0.05, 0.55};
  a.path_mm = {Vec3::Zero(), Vec3(0, -15, 0)};
  s.actions.push_back(a);
  s.duration = 1.5;
  if (!release) return;
  Action r;
  r.type = Action::Type::Release;
  r.start = 1.0;
  r.of = 0;
  s.actions.push_back(r);
  s.duration = 3.5;
}

// A 5 mm probe pressed 10 mm into the front of the organ, held, then withdrawn.
void add_probe(Scenario& s, const SpringModel& m) {
  const Vec3 front = extreme_point_mm(m, -Vec3::UnitY());
  Action a;
  a.type = Action::Type::Probe;
  a.radius_mm = 5.0;
  a.start = 0.0;
  a.end = 1.6;
  const Vec3 touch = front + Vec3(0, -5.0, 0);
  a.path_t = {0.0, 0.5, 1.0, 1.5};
  a.path_mm = {touch, touch + Vec3(0, 10, 0), touch + Vec3(0, 10, 0), touch};
  s.actions.push_back(a);
  s.duration = 2.5;
}

}  // namespace

Scenario make_preset(const std::string& given, const SpringModel& m, double global_fraction) {
  const std::string name = preset_name(given);
  if (std::find(preset_names().begin(), preset_names().end(), name) == preset_names().end())
    throw InputError(
        "scenario " + name,
        "is neither a preset (global-force, grasp, release, probe) nor a scenario file");
  Vec3 lo, hi;
  rest_bounds(m, lo, hi, true);
  const Vec3 extent = 1e3 * (hi - lo);  // mm
  Scenario s;
  s.name = name;
  s.simulation.solver.kind = SolverKind::Projective;
  s.simulation.solver.iterations = 10;
  // A step ends once its update is below kPresetTolerance of its motion, with 10 iterations at
  // most.
  s.simulation.solver.tolerance = kPresetTolerance;
  s.simulation.dt = 1e-3;
  if (name == "global-force")
    add_global_force(s, m, extent, global_fraction);
  else if (name == "grasp" || name == "release")
    add_grasp(s, name == "release");
  else
    add_probe(s, m);
  return s;
}

Scenario load_scenario(const std::string& text, const SpringModel& model) {
  const std::string preset = preset_name(text);
  if (std::find(preset_names().begin(), preset_names().end(), preset) != preset_names().end())
    return make_preset(preset, model);
  std::error_code ec;
  if (!std::filesystem::exists(text, ec))
    throw InputError(
        "--scenario " + text,
        "is neither a preset (global-force, grasp, release, probe) nor an existing file");
  return scenario_from_json(json::read_file(text), text);
}

}  // namespace medspring
