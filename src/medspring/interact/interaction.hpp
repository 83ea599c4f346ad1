#pragma once
/// @file interaction.hpp
/// @brief Tools acting on the tissue: forces on a region, forceps grasps (the paper's nip),
/// release, and a rigid spherical probe with contact. One API for scenarios, the viewer and a
/// haptic loop: each step a tool adds loads, and afterwards reports its reaction force (N),
/// the force the tissue exerts on the tool, which a haptic device would render.

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "medspring/solve/solver.hpp"

namespace medspring {

/// @brief A displacement (m) over time (s), linear between keyframes, held after the last.
struct Path {
  std::vector<double> times;  ///< ascending
  std::vector<Vec3> offsets;  ///< displacement at each time
  Vec3 at(double t) const;
};

/// @brief Something that acts on the tissue for a while.
class Interaction {
 public:
  virtual ~Interaction() = default;
  /// @brief Adds this tool's loads for the step ending at `t_end` (forces, prescribed points).
  virtual void apply(const SpringModel& model, const SimState& state, double t_end,
                     StepLoads& loads) = 0;
  /// @brief After the solver's step: enforce contact, measure the reaction.
  virtual void after_step(const SpringModel& model, const SimState& before, SimState& after,
                          double dt) {}
  /// @brief Whether the tool acts at time t.
  virtual bool active(double t) const = 0;
  /// @brief Force of the tissue on the tool during the last step (N).
  const Vec3& reaction() const { return m_reaction; }
  /// @brief Work the tool did on the tissue during the last step (J), beyond external forces
  /// (which the simulation accounts for itself): what prescribed motion or contact put in.
  double work() const { return m_work; }
  /// @brief Points the tool acts on.
  const std::vector<int>& points() const { return m_points; }
  /// @brief "force", "grasp" or "probe".
  virtual const char* kind() const = 0;
  /// @brief Everything about the tool that changes as it acts (for checkpoints), doubles
  /// exact: its last reaction, work and points, and each kind's own (what a grasp captured and
  /// where it is steered, a probe's path and last step). Its settings come from the scenario.
  virtual nlohmann::json save_state() const;
  /// @brief Restores what save_state() gave, on a tool made with the same settings.
  /// @throws InputError(where, ...) when `j` is not such a state of this kind of tool
  virtual void restore_state(const nlohmann::json& j, const std::string& where);

 protected:
  Vec3 m_reaction = Vec3::Zero();
  double m_work = 0;
  std::vector<int> m_points;
};

/// @brief Surface points within `radius` (m) of `center` (at rest positions), nearest first;
/// at least the nearest one.
std::vector<int> surface_points_near(const SpringModel& model, const Vec3& center, double radius);

/// @brief The surface point farthest along `direction` (rest positions; ties: the lower index).
int extreme_surface_point(const SpringModel& model, const Vec3& direction);
/// @brief The surface point nearest to `p` (rest positions).
int nearest_surface_point(const SpringModel& model, const Vec3& p);
/// @brief The surface point nearest to `p` at positions `x` (3n, m); `distance` gets how far (m).
int nearest_surface_point(const SpringModel& model, const Eigen::VectorXd& x, const Vec3& p,
                          double* distance = nullptr);
/// @brief The surface points within `radius` (m) of surface point `point` at positions `x`
/// (3n, m), `point` included, in ascending order.
std::vector<int> surface_points_around(const SpringModel& model, const Eigen::VectorXd& x,
                                       int point, double radius);

/// @brief A force spread over points in proportion to their mass (times `weights`, when
/// given: one per point, e.g. a falloff toward the region's edge), ramped up linearly over
/// `ramp` seconds from `start`, held until `end`.
class RegionForce final : public Interaction {
 public:
  RegionForce(std::vector<int> points, const Vec3& total_force, double start, double end,
              double ramp, std::vector<double> weights = {});
  void apply(const SpringModel& model, const SimState& state, double t_end,
             StepLoads& loads) override;
  bool active(double t) const override { return t > m_start && t <= m_end; }
  const char* kind() const override { return "force"; }
  void restore_state(const nlohmann::json& j, const std::string& where) override;

 private:
  Vec3 m_force;
  double m_start, m_end, m_ramp;
  std::vector<double> m_weights;
};

/// @brief Forceps: from `start` the grasped points are held and carried along `path`
/// (relative to where they were when grasped) until `release` (infinity: never).
class Grasp final : public Interaction {
 public:
  Grasp(std::vector<int> points, Path path, double start, double release);
  void apply(const SpringModel& model, const SimState& state, double t_end,
             StepLoads& loads) override;
  void after_step(const SpringModel& model, const SimState& before, SimState& after,
                  double dt) override;
  bool active(double t) const override { return t > m_start && t <= m_release; }
  const char* kind() const override { return "grasp"; }
  nlohmann::json save_state() const override;
  void restore_state(const nlohmann::json& j, const std::string& where) override;
  /// @brief Whether the jaws are closed (the grasped points captured).
  bool holding() const { return m_holding; }
  /// @brief Jaw position (m): the grasped points' centroid when grasped plus the path.
  Vec3 jaw_position(double t) const;
  /// @brief From now on, holds the grasped points `offset` (m) from where they were grasped:
  /// a hand on the forceps (the viewer's drag, a haptic device) instead of a path.
  void steer(const Vec3& offset) {
    m_steered = true;
    m_steer_offset = offset;
  }

 private:
  Vec3 offset_at(double t) const {
    return m_steered ? m_steer_offset : Vec3(m_path.at(t) - m_path.at(m_start));
  }
  Path m_path;
  double m_start, m_release;
  bool m_holding = false, m_steered = false;
  Vec3 m_steer_offset = Vec3::Zero();
  std::vector<Vec3> m_grasped_at;  // positions when grasped
  Vec3 m_centroid = Vec3::Zero();
};

/// @brief A rigid sphere of `radius` (m) whose centre follows `center` (absolute positions,
/// m) from `start` to `end`; surface points never end a step inside it.
class Probe final : public Interaction {
 public:
  Probe(const Path& center, double radius, double start, double end);
  void apply(const SpringModel& model, const SimState& state, double t_end,
             StepLoads& loads) override;
  void after_step(const SpringModel& model, const SimState& before, SimState& after,
                  double dt) override;
  bool active(double t) const override { return t > m_start && t <= m_end; }
  const char* kind() const override { return "probe"; }
  nlohmann::json save_state() const override;
  void restore_state(const nlohmann::json& j, const std::string& where) override;
  Vec3 center(double t) const { return m_center.at(t); }
  /// @brief From now on, the probe's centre stays at `center` (m): a hand on the probe.
  void steer(const Vec3& center) { m_center = Path{{0.0}, {center}}; }
  double radius() const { return m_radius; }

 private:
  Path m_center;
  double m_radius, m_start, m_end, m_t_end = 0;
};

}  // namespace medspring
