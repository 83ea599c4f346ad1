#include "realtime_bench.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>

#include "medspring/interact/interaction.hpp"

namespace medspring::bench {

namespace {

// The device's cycle: the jaws close on the pole, pull it kPull out over kPullTime, hold, open
// at kOpenAt, and the tissue recovers until the next cycle.
constexpr double kCycle = 2.5, kPull = 0.008, kPullTime = 1.0, kOpenAt = 1.5;  // s, m, s, s

std::shared_ptr<ScriptedDevice> grasping_hand(const SpringModel& model) {
  const int pole = extreme_surface_point(model, -Vec3::UnitY());  // LPS: anterior is -y
  const Vec3 tip = model.rest_positions.segment<3>(3 * pole);
  return std::make_shared<ScriptedDevice>(
      [tip](double t) {
        const double c = std::fmod(t, kCycle);
        const double out = c < kOpenAt ? kPull * std::min(1.0, c / kPullTime) : 0.0;
        return Vec3(tip - Vec3(0, out, 0));
      },
      [](double t) { return std::fmod(t, kCycle) < kOpenAt ? 1.0 : 0.0; });
}

}  // namespace

LoopBenchResult run_loop_bench(const SpringModel& model, const LoopBenchOptions& o) {
  RealtimeOptions ro;
  ro.rate_hz = o.rate_hz;
  ro.simulation.dt = 1.0 / o.rate_hz;
  ro.simulation.solver.kind = SolverKind::Projective;
  ro.simulation.solver.iterations = 10;
  ro.simulation.solver.tolerance = o.tolerance;
  ro.simulation.solver.threads = o.threads;
  ro.spin_s = o.spin_s;
  ro.priority = o.priority;
  ro.lateness_samples = static_cast<long>(o.rate_hz * o.seconds * 1.1) + 1000;
  RealtimeLoop loop({model}, ro);
  auto hand = grasping_hand(model);
  loop.set_device(hand);
  std::atomic<bool> done{false};
  std::atomic<long> frames{0};
  std::atomic<int> grasps{0};
  std::thread render([&] {
    Eigen::VectorXd x;
    bool held = false;
    const auto period = std::chrono::duration<double>(1.0 / o.render_hz);
    auto next = std::chrono::steady_clock::now();
    while (!done.load()) {
      loop.positions(0, x);
      const bool holding = loop.stats().holding;
      if (holding && !held) ++grasps;
      held = holding;
      ++frames;
      next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
      std::this_thread::sleep_until(next);
    }
  });
  loop.start();
  std::this_thread::sleep_for(std::chrono::duration<double>(o.seconds));
  loop.stop();
  done = true;
  render.join();
  LoopBenchResult r;
  r.lateness = loop.lateness();
  const RealtimeStats s = loop.stats();
  r.ticks = s.steps;
  r.rate_hz = s.steps / o.seconds;
  r.step_us = s.step_us;
  r.frames = frames.load();
  r.max_device_force_n = hand->max_force();
  r.grasps = grasps.load();
  return r;
}

double highest_rate(const SpringModel& model, const LoopBenchOptions& options,
                    const std::vector<double>& rates, std::vector<LoopBenchResult>* results) {
  double best = 0;
  for (double rate : rates) {
    LoopBenchOptions o = options;
    o.rate_hz = rate;
    const LoopBenchResult r = run_loop_bench(model, o);
    if (results) results->push_back(r);
    if (r.lateness.p99 <= 0.1 / rate) best = rate;
  }
  return best;
}

}  // namespace medspring::bench
