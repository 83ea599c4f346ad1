#include "medspring/interact/interaction.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "medspring/core/error.hpp"
#include "medspring/core/exact_json.hpp"
#include "medspring/model/spring_forces.hpp"

namespace medspring {

Vec3 Path::at(double t) const {
  if (times.empty()) return Vec3::Zero();
  if (t <= times.front()) return offsets.front();
  for (size_t k = 1; k < times.size(); ++k)
    if (t <= times[k]) {
      const double a = (t - times[k - 1]) / std::max(times[k] - times[k - 1], 1e-15);
      return (1 - a) * offsets[k - 1] + a * offsets[k];
    }
  return offsets.back();
}

namespace {

void require_kind(const nlohmann::json& j, const char* kind, const std::string& where) {
  if (!j.is_object()) throw InputError(where, "expected a tool's state (an object)");
  if (!j.contains("kind") || j["kind"] != kind)
    throw InputError(where,
                     "is the state of " +
                         (j.contains("kind") ? "a " + j["kind"].dump() : std::string("no tool")) +
                         ", not of a " + kind + " (the scenario's tools differ)");
}

}  // namespace

nlohmann::json Interaction::save_state() const {
  return {{"kind", kind()},
          {"reaction", exact::vec(m_reaction)},
          {"work", exact::number(m_work)},
          {"points", m_points}};
}

void Interaction::restore_state(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw InputError(where, "expected a tool's state (an object)");
  require_kind(j, kind(), where);
  for (const char* key : {"reaction", "work", "points"})
    if (!j.contains(key)) throw InputError(where, std::string("has no \"") + key + "\"");
  const Vec3 reaction = exact::read_vec(j["reaction"], where + ".reaction");
  const double work = exact::read_number(j["work"], where + ".work");
  const nlohmann::json& pts = j["points"];
  if (!pts.is_array()) throw InputError(where + ".points", "expected an array of point indices");
  std::vector<int> points;
  for (const auto& p : pts) {
    if (!p.is_number_integer() || p.get<long long>() < 0 || p.get<long long>() > 2147483647)
      throw InputError(where + ".points", "expected point indices (whole numbers >= 0)");
    points.push_back(p.get<int>());
  }
  m_reaction = reaction;
  m_work = work;
  m_points = std::move(points);
}

namespace {

// A force's or grasp's points are its settings: the state must name the same ones.
void require_same_points(const std::vector<int>& mine, const char* kind, const nlohmann::json& j,
                         const std::string& where) {
  require_kind(j, kind, where);
  if (j.contains("points") && j["points"] != nlohmann::json(mine))
    throw InputError(where + ".points", "are not this tool's points (another model or scenario)");
}

}  // namespace

std::vector<int> surface_points_near(const SpringModel& m, const Vec3& c, double radius) {
  std::vector<std::pair<double, int>> d;
  for (int i = 0; i < m.surface_points; ++i)
    d.emplace_back((m.rest_positions.segment<3>(3 * i) - c).norm(), i);
  std::sort(d.begin(), d.end());
  std::vector<int> out;
  for (const auto& [dist, i] : d)
    if (dist <= radius || out.empty()) out.push_back(i);
  return out;
}

int extreme_surface_point(const SpringModel& m, const Vec3& dir) {
  int best = 0;
  for (int i = 1; i < m.surface_points; ++i)
    if (m.rest_positions.segment<3>(3 * i).dot(dir) >
        m.rest_positions.segment<3>(3 * best).dot(dir))
      best = i;
  return best;
}

int nearest_surface_point(const SpringModel& m, const Vec3& p) {
  return surface_points_near(m, p, 0).front();
}

int nearest_surface_point(const SpringModel& m, const Eigen::VectorXd& x, const Vec3& p,
                          double* distance) {
  int best = 0;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (int i = 0; i < m.surface_points; ++i) {
    const double d2 = (x.segment<3>(3 * i) - p).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best = i;
    }
  }
  if (distance) *distance = std::sqrt(best_d2);
  return best;
}

std::vector<int> surface_points_around(const SpringModel& m, const Eigen::VectorXd& x, int point,
                                       double radius) {
  std::vector<int> out;
  const Vec3 c = x.segment<3>(3 * point);
  for (int i = 0; i < m.surface_points; ++i)
    if (i == point || (x.segment<3>(3 * i) - c).norm() <= radius) out.push_back(i);
  return out;
}

RegionForce::RegionForce(std::vector<int> points, const Vec3& total_force, double start, double end,
                         double ramp, std::vector<double> weights)
    : m_force(total_force),
      m_start(start),
      m_end(end),
      m_ramp(ramp),
      m_weights(std::move(weights)) {
  m_points = std::move(points);
  if (m_weights.empty()) m_weights.assign(m_points.size(), 1.0);
  MEDSPRING_ASSERT(m_weights.size() == m_points.size(), "one weight per point of the region");
}

void RegionForce::apply(const SpringModel& m, const SimState&, double t_end, StepLoads& loads) {
  m_reaction.setZero();
  if (!active(t_end)) return;
  const double scale = m_ramp > 0 ? std::min(1.0, (t_end - m_start) / m_ramp) : 1.0;
  double total = 0;
  for (size_t k = 0; k < m_points.size(); ++k) total += m.mass[m_points[k]] * m_weights[k];
  if (!(total > 0)) return;
  for (size_t k = 0; k < m_points.size(); ++k) {
    const int i = m_points[k];
    loads.force.segment<3>(3 * i) += scale * m_force * (m.mass[i] * m_weights[k] / total);
  }
  m_reaction = -scale * m_force;  // the tissue pushes back on whatever pushes it
}

void RegionForce::restore_state(const nlohmann::json& j, const std::string& where) {
  require_same_points(m_points, kind(), j, where);
  Interaction::restore_state(j, where);
}

Grasp::Grasp(std::vector<int> points, Path path, double start, double release)
    : m_path(std::move(path)), m_start(start), m_release(release) {
  m_points = std::move(points);
  std::sort(m_points.begin(), m_points.end());
}

Vec3 Grasp::jaw_position(double t) const {
  return m_centroid + offset_at(t);
}

void Grasp::apply(const SpringModel&, const SimState& s, double t_end, StepLoads& loads) {
  m_work = 0;
  if (!active(t_end)) {
    m_holding = false;
    m_reaction.setZero();
    return;
  }
  if (!m_holding) {
    // Close the jaws: remember where the grasped points are now.
    m_holding = true;
    m_grasped_at.clear();
    m_centroid.setZero();
    for (int i : m_points) {
      m_grasped_at.push_back(s.x.segment<3>(3 * i));
      m_centroid += m_grasped_at.back();
    }
    m_centroid /= static_cast<double>(m_points.size());
  }
  // Merge into the (ascending) fixed list.
  const Vec3 offset = offset_at(t_end);
  std::vector<std::pair<int, Vec3>> merged;
  for (size_t c = 0; c < loads.fixed.size(); ++c)
    merged.emplace_back(loads.fixed[c], loads.targets[c]);
  for (size_t c = 0; c < m_points.size(); ++c)
    merged.emplace_back(m_points[c], m_grasped_at[c] + offset);
  std::sort(merged.begin(), merged.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  merged.erase(std::unique(merged.begin(), merged.end(),
                           [](const auto& a, const auto& b) { return a.first == b.first; }),
               merged.end());
  loads.fixed.clear();
  loads.targets.clear();
  for (const auto& [i, t] : merged) {
    loads.fixed.push_back(i);
    loads.targets.push_back(t);
  }
}

void Grasp::after_step(const SpringModel& m, const SimState& before, SimState& after, double dt) {
  if (!m_holding) return;
  // The jaws supply whatever the held points need beyond the tissue's own forces:
  // F_jaw = sum (m a - f_tissue); the tissue pulls on the jaws with the opposite.
  Eigen::VectorXd f = Eigen::VectorXd::Zero(after.x.size());
  add_elastic_forces(m, after.x, f);
  add_damping_forces(m, after.x, after.v, f);
  Vec3 jaw = Vec3::Zero();
  m_work = 0;
  for (int i : m_points) {
    const Vec3 a = (after.v.segment<3>(3 * i) - before.v.segment<3>(3 * i)) / dt;
    const Vec3 fi = m.mass[i] * a - f.segment<3>(3 * i);
    jaw += fi;
    m_work += fi.dot(after.x.segment<3>(3 * i) - before.x.segment<3>(3 * i));
  }
  m_reaction = -jaw;
}

nlohmann::json Grasp::save_state() const {
  nlohmann::json j = Interaction::save_state();
  j["holding"] = m_holding;
  j["steered"] = m_steered;
  j["steer_offset"] = exact::vec(m_steer_offset);
  j["grasped_at"] = exact::array(m_grasped_at);
  j["centroid"] = exact::vec(m_centroid);
  return j;
}

void Grasp::restore_state(const nlohmann::json& j, const std::string& where) {
  require_same_points(m_points, kind(), j, where);
  for (const char* key : {"holding", "steered", "steer_offset", "grasped_at", "centroid"})
    if (!j.is_object() || !j.contains(key))
      throw InputError(where, std::string("has no \"") + key + "\"");
  if (!j["holding"].is_boolean() || !j["steered"].is_boolean())
    throw InputError(where, "expected \"holding\" and \"steered\" as true or false");
  const std::vector<Vec3> grasped = exact::read_points(j["grasped_at"], where + ".grasped_at");
  const bool holding = j["holding"].get<bool>();
  if (holding && grasped.size() != m_points.size())
    throw InputError(where + ".grasped_at", "holds " + std::to_string(grasped.size()) +
                                                " points; expected " +
                                                std::to_string(m_points.size()));
  const Vec3 steer = exact::read_vec(j["steer_offset"], where + ".steer_offset");
  const Vec3 centroid = exact::read_vec(j["centroid"], where + ".centroid");
  Interaction::restore_state(j, where);
  m_holding = holding;
  m_steered = j["steered"].get<bool>();
  m_steer_offset = steer;
  m_grasped_at = grasped;
  m_centroid = centroid;
}

Probe::Probe(const Path& center, double radius, double start, double end)
    : m_center(center), m_radius(radius), m_start(start), m_end(end) {}

void Probe::apply(const SpringModel&, const SimState&, double t_end, StepLoads&) {
  m_t_end = t_end;
  m_reaction.setZero();
}

void Probe::after_step(const SpringModel& m, const SimState&, SimState& after, double dt) {
  m_points.clear();
  m_reaction.setZero();
  m_work = 0;
  if (!active(m_t_end)) return;
  const Vec3 c = m_center.at(m_t_end);
  const Vec3 vc = (c - m_center.at(m_t_end - dt)) / dt;
  Vec3 impulse = Vec3::Zero();
  for (int i = 0; i < m.surface_points; ++i) {
    const Vec3 r = after.x.segment<3>(3 * i) - c;
    const double dist = r.norm();
    if (dist >= m_radius) continue;
    const Vec3 n = dist > 1e-12 ? Vec3(r / dist) : Vec3::UnitZ();
    const Vec3 old_x = after.x.segment<3>(3 * i), old_v = after.v.segment<3>(3 * i);
    after.x.segment<3>(3 * i) = c + m_radius * n;
    // Pushed out with the probe: no velocity into it, relative to the probe's own.
    Vec3 v = old_v + (after.x.segment<3>(3 * i) - old_x) / dt;
    const double vn = (v - vc).dot(n);
    if (vn < 0) v -= vn * n;
    after.v.segment<3>(3 * i) = v;
    impulse += m.mass[i] * (v - old_v);
    // An upper bound of the push's work: force times displacement, and the kinetic energy it
    // changed.
    m_work += std::abs((m.mass[i] * (v - old_v) / dt).dot(after.x.segment<3>(3 * i) - old_x)) +
              std::abs(0.5 * m.mass[i] * (v.squaredNorm() - old_v.squaredNorm()));
    m_points.push_back(i);
  }
  m_reaction = -impulse / dt;
}

nlohmann::json Probe::save_state() const {
  nlohmann::json j = Interaction::save_state();
  j["path_t"] = exact::array(m_center.times.data(), m_center.times.size());
  j["path"] = exact::array(m_center.offsets);
  j["t_end"] = exact::number(m_t_end);
  return j;
}

void Probe::restore_state(const nlohmann::json& j, const std::string& where) {
  for (const char* key : {"path_t", "path", "t_end"})
    if (!j.is_object() || !j.contains(key))
      throw InputError(where, std::string("has no \"") + key + "\"");
  Path center;
  center.times = exact::read_array(j["path_t"], where + ".path_t");
  center.offsets = exact::read_points(j["path"], where + ".path");
  if (center.offsets.size() != center.times.size())
    throw InputError(where + ".path", "expected one centre per time of path_t");
  const double t_end = exact::read_number(j["t_end"], where + ".t_end");
  Interaction::restore_state(j, where);
  m_center = std::move(center);
  m_t_end = t_end;
}

}  // namespace medspring
