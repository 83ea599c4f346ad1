#pragma once
/// @file device.hpp
/// @brief What drives a tool in the real-time loop: a haptic device, a tracker or a script.
/// Each tick the loop asks the device for its pose and hands it back the force to render.
/// Positions are metres in the model's frame (LPS), forces newtons, times seconds.

#include <Eigen/Geometry>
#include <functional>
#include <vector>

#include "medspring/core/types.hpp"
#include "medspring/realtime/triple_buffer.hpp"

namespace medspring {

/// @brief A device's state at one tick.
struct DevicePose {
  Vec3 position = Vec3::Zero();                                     ///< the tool's tip (m)
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  ///< the tool's orientation
  bool has_orientation = false;  ///< whether `orientation` was measured
  double jaw = 0;  ///< grasp: 0 open to 1 closed (a button: 0 or 1); the jaws close at 0.5 and up
};

/// @brief A device as the loop sees it. Both calls come from the loop's thread, once a tick.
class Device {
 public:
  virtual ~Device() = default;
  /// @brief The pose at simulated time `time_s` (s). A non-finite position stops the device.
  virtual DevicePose poll(double time_s) = 0;
  /// @brief The force to render on the device (N), already clamped to the coupling's maximum.
  virtual void render(const Vec3& force_n) = 0;
};

/// @brief A device made of two functions (a C callback, a Python function, a driver's).
class CallbackDevice final : public Device {
 public:
  CallbackDevice(std::function<DevicePose(double)> poll, std::function<void(const Vec3&)> render)
      : m_poll(std::move(poll)), m_render(std::move(render)) {}
  DevicePose poll(double time_s) override { return m_poll(time_s); }
  void render(const Vec3& force_n) override {
    if (m_render) m_render(force_n);
  }

 private:
  std::function<DevicePose(double)> m_poll;
  std::function<void(const Vec3&)> m_render;
};

/// @brief A device whose pose another thread sets (a tracker's driver, a Python script) and
/// whose rendered force another thread reads, neither ever making the loop wait: the latest
/// pose goes in and the latest force comes out through triple buffers. One thread sets poses.
class LatestPoseDevice final : public Device {
 public:
  /// @brief The pose the loop takes at its next tick (the setting thread).
  void set_pose(const DevicePose& pose) {
    m_pose.back() = pose;
    m_pose.publish();
  }
  /// @brief The force the loop last rendered (N; any thread).
  Vec3 force() {
    Vec3 f;
    m_force.read(f);
    return f;
  }
  DevicePose poll(double) override {
    m_pose.read(m_last);
    return m_last;
  }
  void render(const Vec3& force_n) override {
    m_force.back() = force_n;
    m_force.publish();
  }

 private:
  TripleBuffer<DevicePose> m_pose;
  TripleBuffer<Vec3> m_force{Vec3::Zero()};
  DevicePose m_last;
};

/// @brief Energy exchanged at a device's port: the work the rendered forces did on the device
/// (J). A passive system never gives the device more energy than the device put in, so
/// delivered() stays at or below zero from the start (Hannaford and Ryu's passivity observer).
class PassivityObserver {
 public:
  /// @brief The force `force_n` was rendered while the device moved by `displacement_m`.
  void observe(const Vec3& force_n, const Vec3& displacement_m) {
    const double w = force_n.dot(displacement_m);
    m_delivered += w;
    (w > 0 ? m_out : m_in) += std::abs(w);
    m_max_delivered = std::max(m_max_delivered, m_delivered);
  }
  /// @brief Net energy the rendered forces gave the device so far (J; <= 0 while passive).
  double delivered() const { return m_delivered; }
  /// @brief The most delivered() has been at any time (J).
  double max_delivered() const { return m_max_delivered; }
  /// @brief Energy the device put in (J) and the rendered forces gave back (J), each summed.
  double energy_in() const { return m_in; }
  double energy_out() const { return m_out; }

 private:
  double m_delivered = 0, m_max_delivered = 0, m_in = 0, m_out = 0;
};

/// @brief A hand holding the device: the handle (its mass) follows the hand's path through
/// the hand's stiffness and damping, and the rendered force pushes it too, as a real hand
/// lets a device move. Without one the device is where the script says (a position source).
struct HandModel {
  double handle_mass_kg = 0.05;  ///< the device's moving mass (a desktop arm: about 50 g)
  double stiffness = 1000;       ///< N/m: a firm grip
  double damping = 5;            ///< N s/m
};

/// @brief A device that follows a path in time: keyframes of the tip (linear between them,
/// held after the last) and of the jaw (each held until the next keyframe). For tests and
/// benchmarks; it keeps the forces it was given and a PassivityObserver.
class ScriptedDevice final : public Device {
 public:
  struct Keyframe {
    double time_s = 0;
    Vec3 position = Vec3::Zero();  ///< m
    double jaw = 0;
  };
  /// @param keyframes ascending in time (at least one)
  /// @param hand a hand holding the handle, or none (the handle is exactly on the path)
  explicit ScriptedDevice(std::vector<Keyframe> keyframes, const HandModel* hand = nullptr);
  /// @brief A path given as a function of time (a press, an oscillation), jaw from `jaw`.
  ScriptedDevice(std::function<Vec3(double)> path, std::function<double(double)> jaw,
                 const HandModel* hand = nullptr);

  DevicePose poll(double time_s) override;
  void render(const Vec3& force_n) override { m_force = force_n; }

  /// @brief The script's own tip position at `time_s` (m), before any hand.
  Vec3 scripted(double time_s) const;
  const Vec3& last_force() const { return m_force; }
  double max_force() const { return m_max_force; }
  const PassivityObserver& passivity() const { return m_observer; }

 private:
  std::vector<Keyframe> m_keys;
  std::function<Vec3(double)> m_path;
  std::function<double(double)> m_jaw;
  bool m_has_hand = false;
  HandModel m_hand;
  bool m_started = false;
  double m_time = 0;
  Vec3 m_handle = Vec3::Zero(), m_handle_velocity = Vec3::Zero();
  Vec3 m_force = Vec3::Zero();
  double m_max_force = 0;
  PassivityObserver m_observer;
};

}  // namespace medspring
