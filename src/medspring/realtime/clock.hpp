#pragma once
/// @file clock.hpp
/// @brief The time a real-time loop keeps: the wall's (a steady clock) for devices, or a
/// virtual one that jumps to each deadline, so a test of the loop's behaviour never depends
/// on how fast the machine is.

#include <chrono>

namespace medspring {

/// @brief Seconds since some start, and a way to wait for a later time.
class Clock {
 public:
  virtual ~Clock() = default;
  /// @brief Now (s, from the clock's own start).
  virtual double now() = 0;
  /// @brief Returns at `time_s` or later (at once when it has passed).
  virtual void sleep_until(double time_s) = 0;
};

/// @brief std::chrono::steady_clock, in seconds since the clock was made. Waits by sleeping
/// to `spin_s` before the deadline and spinning the rest, which a timer's wake-up delay (tens
/// of microseconds) would otherwise add to every tick.
class WallClock final : public Clock {
 public:
  explicit WallClock(double spin_s = 0) : m_spin_s(spin_s) {}
  double now() override {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - m_start).count();
  }
  void sleep_until(double time_s) override;

 private:
  std::chrono::steady_clock::time_point m_start = std::chrono::steady_clock::now();
  double m_spin_s;
};

/// @brief A clock that stands still until asked to wait, then is at the time it waited for.
class VirtualClock final : public Clock {
 public:
  double now() override { return m_now; }
  void sleep_until(double time_s) override {
    if (time_s > m_now) m_now = time_s;
  }
  /// @brief Moves the clock on by `seconds` (what a step "costs" in a test).
  void advance(double seconds) { m_now += seconds; }

 private:
  double m_now = 0;
};

}  // namespace medspring
