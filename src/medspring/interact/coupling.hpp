#pragma once
/// @file coupling.hpp
/// @brief The virtual coupling between a device and the tissue (Colgate, Stanley and Brown
/// 1995; Adams and Hannaford 1999): the device does not move the grasped tissue directly; a
/// spring and damper between the device and the grasped patch pull them together, the patch
/// feels their force and the device the opposite, clamped to what the device can render.
///
/// The force is computed from the start of each step (the device's pose is sampled once a
/// tick), so it is an explicit force on the patch: stable while K h^2 / m and B h / m stay
/// small, m the patch's mass and h the step; and the sampled spring gives back energy unless
/// B > K h / 2 (Colgate's condition). The coupling keeps both by capping K at m / h^2 and B at
/// m / h for the patch it holds, and keeps B above K h when that cap lowers K.

#include <vector>

#include "medspring/interact/interaction.hpp"

namespace medspring {

/// @brief The spring and damper between a device and its tool, and the device's force limit.
struct VirtualCoupling {
  double stiffness = 300;  ///< K (N/m): 0.3 N/mm, within what desktop devices render steadily
  double damping = 0.5;    ///< B (N s/m): well above K h / 2 = 0.15 at 1 ms
  double max_force = 5;    ///< N: the device's continuous peak (desktop arms: 3-8 N)
  /// Cap K and B at what an explicit force on the grasped patch carries at this step (see the
  /// file's comment). Off only to show what an unstable coupling does.
  bool cap_to_patch = true;
};

/// @brief The coupling's force on the tool's side (N): K (device - tool) + B (device velocity -
/// tool velocity), clamped to `max_force` in length. Positions m, velocities m/s.
Vec3 coupling_force(const VirtualCoupling& c, const Vec3& device, const Vec3& device_velocity,
                    const Vec3& tool, const Vec3& tool_velocity);

/// @brief Forceps held by a device through a virtual coupling: the grasped points keep their
/// places relative to each other only through the tissue; the coupling's force is spread over
/// them by mass, pulling their centroid toward the device's tip (plus the offset it had when
/// the jaws closed). reaction() is the force of the tissue on the tool, which is what the
/// device renders (force_on_device()).
class CoupledGrasp final : public Interaction {
 public:
  /// @param points the grasped surface points (their centroid is the tool's position)
  /// @param coupling spring, damper and clamp; capped to the patch's mass and `dt` (s)
  CoupledGrasp(const SpringModel& model, std::vector<int> points, const VirtualCoupling& coupling,
               double dt);
  /// @brief Where the device is for the next step (m) and how fast it moves (m/s). The first
  /// call also fixes the offset between the device and the grasped points.
  void set_device(const SimState& state, const Vec3& position, const Vec3& velocity);
  void apply(const SpringModel& model, const SimState& state, double t_end,
             StepLoads& loads) override;
  bool active(double) const override { return true; }
  const char* kind() const override { return "coupled-grasp"; }
  /// @brief The force to render on the device (N), the same as reaction().
  const Vec3& force_on_device() const { return m_reaction; }
  /// @brief The stiffness and damping in use after the cap (N/m, N s/m).
  double stiffness() const { return m_k; }
  double damping() const { return m_b; }

 private:
  void centroid(const SimState& s, Vec3& x, Vec3& v) const;
  VirtualCoupling m_coupling;
  double m_k = 0, m_b = 0, m_patch_mass = 0;
  std::vector<double> m_share;  // each point's share of the force (its mass over the patch's)
  bool m_placed = false;
  Vec3 m_offset = Vec3::Zero();  // grasped centroid minus device, when the jaws closed
  Vec3 m_device = Vec3::Zero(), m_device_velocity = Vec3::Zero();
};

}  // namespace medspring
