#include "medspring/realtime/device.hpp"

#include <algorithm>
#include <cmath>

#include "medspring/core/error.hpp"

namespace medspring {

ScriptedDevice::ScriptedDevice(std::vector<Keyframe> keyframes, const HandModel* hand)
    : m_keys(std::move(keyframes)) {
  if (m_keys.empty()) throw InputError("device script", "expected at least one keyframe");
  for (size_t k = 1; k < m_keys.size(); ++k)
    if (!(m_keys[k].time_s >= m_keys[k - 1].time_s))
      throw InputError("device script keyframe " + std::to_string(k),
                       "expected times in ascending order");
  if (hand) {
    m_has_hand = true;
    m_hand = *hand;
  }
}

ScriptedDevice::ScriptedDevice(std::function<Vec3(double)> path, std::function<double(double)> jaw,
                               const HandModel* hand)
    : m_path(std::move(path)), m_jaw(std::move(jaw)) {
  if (!m_path) throw InputError("device script", "expected a path");
  if (hand) {
    m_has_hand = true;
    m_hand = *hand;
  }
}

Vec3 ScriptedDevice::scripted(double t) const {
  if (m_path) return m_path(t);
  if (t <= m_keys.front().time_s) return m_keys.front().position;
  for (size_t k = 1; k < m_keys.size(); ++k)
    if (t <= m_keys[k].time_s) {
      const double span = m_keys[k].time_s - m_keys[k - 1].time_s;
      const double a = span > 0 ? (t - m_keys[k - 1].time_s) / span : 1.0;
      return (1 - a) * m_keys[k - 1].position + a * m_keys[k].position;
    }
  return m_keys.back().position;
}

DevicePose ScriptedDevice::poll(double t) {
  const Vec3 target = scripted(t);
  const Vec3 before = m_handle;
  if (!m_started) {
    m_started = true;
    m_handle = target;
    m_handle_velocity.setZero();
  } else if (!m_has_hand) {
    m_handle = target;
  } else {
    // The handle between the hand and the rendered force, by semi-implicit Euler in steps of
    // at most 0.1 ms (the grip's period is about 45 ms).
    const double span = t - m_time;
    const int parts = std::max(1, static_cast<int>(std::ceil(span / 1e-4)));
    const double h = span / parts;
    const Vec3 from = scripted(m_time);
    for (int k = 1; k <= parts; ++k) {
      const Vec3 hand = from + (target - from) * (static_cast<double>(k) / parts);
      const Vec3 hand_velocity = span > 0 ? Vec3((target - from) / span) : Vec3::Zero();
      const Vec3 f = m_hand.stiffness * (hand - m_handle) +
                     m_hand.damping * (hand_velocity - m_handle_velocity) + m_force;
      m_handle_velocity += h * f / m_hand.handle_mass_kg;
      m_handle += h * m_handle_velocity;
    }
  }
  m_observer.observe(m_force, m_handle - before);
  m_max_force = std::max(m_max_force, m_force.norm());
  m_time = t;
  DevicePose pose;
  pose.position = m_handle;
  if (m_jaw) {
    pose.jaw = m_jaw(t);
  } else if (!m_keys.empty()) {
    pose.jaw = m_keys.front().jaw;
    for (const Keyframe& k : m_keys)
      if (k.time_s <= t) pose.jaw = k.jaw;
  }
  return pose;
}

}  // namespace medspring
