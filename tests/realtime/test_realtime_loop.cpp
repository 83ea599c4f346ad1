// The real-time loop: commands between steps, a device through the virtual coupling, its
// passivity, lateness, and its threads (the last test is the one ThreadSanitizer runs with a
// render thread and a commanding thread). Every test but the last runs on a VirtualClock, so
// none depends on the machine's speed.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "medspring/core/error.hpp"
#include "medspring/interact/interaction.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/model/surface_model.hpp"
#include "medspring/realtime/realtime_loop.hpp"

using namespace medspring;

namespace {

constexpr double kPi = 3.14159265358979323846;

SpringModel ball() {
  return build_surface_model(make_icosphere(2, 30.0));
}

RealtimeOptions quick_options() {
  RealtimeOptions o;
  o.simulation.solver.iterations = 2;
  return o;
}

double x_of(const Eigen::VectorXd& x, int point) {
  return x[3 * point];
}

}  // namespace

TEST(RealtimeLoop, AGraspSteeredByHandPullsBothModelsAndReleaseLetsThemBack) {
  const SpringModel m = ball();
  RealtimeLoop loop({m, m}, quick_options());
  ASSERT_EQ(loop.models(), 2);
  VirtualClock clock;
  const int pole = extreme_surface_point(m, Vec3::UnitX());
  ASSERT_TRUE(loop.grasp(pole, 0.004));
  ASSERT_TRUE(loop.steer(Vec3(0.008, 0, 0)));
  loop.run_ticks(200, clock);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(x_of(loop.positions(i), pole) - m.rest_positions[3 * pole], 0.008, 1e-9)
        << "model " << i;
    EXPECT_LT(loop.stats().tool_force[i].x(), -1e-3);  // the tissue pulls the forceps back
  }
  EXPECT_NEAR(clock.now(), 0.2, 1e-12);  // 200 ticks at 1 kHz
  loop.release();
  loop.run_ticks(3000, clock);
  EXPECT_LT(std::abs(x_of(loop.positions(0), pole) - m.rest_positions[3 * pole]), 5e-4);
  EXPECT_EQ(loop.stats().steps, 3200);
}

TEST(RealtimeLoop, PauseStepAndResetDoWhatTheySay) {
  const SpringModel m = ball();
  RealtimeLoop loop({m}, RealtimeOptions{});
  VirtualClock clock;
  loop.push(extreme_surface_point(m, Vec3::UnitZ()), 0.01, Vec3(0, 0, -0.5));
  loop.run_ticks(100, clock);
  loop.set_paused(true);
  loop.run_ticks(50, clock);
  EXPECT_EQ(loop.stats().steps, 100);
  EXPECT_TRUE(loop.stats().paused);
  loop.step_once();
  loop.run_ticks(10, clock);
  EXPECT_EQ(loop.stats().steps, 101);
  EXPECT_GT((loop.positions(0) - m.rest_positions).norm(), 1e-4);  // the push moved it
  loop.reset();
  loop.set_paused(false);
  loop.run_ticks(5, clock);
  EXPECT_LT((loop.positions(0) - m.rest_positions).norm(), 1e-6);  // rest, tools dropped
}

TEST(RealtimeLoop, NewParametersKeepTheMotionAndTheTools) {
  const SpringModel m = ball();
  RealtimeLoop loop({m}, RealtimeOptions{});
  VirtualClock clock;
  const int pole = extreme_surface_point(m, Vec3::UnitX());
  loop.grasp(pole, 0.004);
  loop.steer(Vec3(0.005, 0, 0));
  loop.run_ticks(100, clock);
  const double soft = loop.stats().tool_force[0].norm();
  std::array<double, kSpringFamilies> k, c;
  k.fill(4.0);
  c.fill(1.0);
  loop.set_family_factors(k, c);
  loop.set_solver(SolverKind::ImplicitEuler, 5, 1e-3);
  loop.run_ticks(300, clock);
  // Still held where the hand put it, and four times stiffer tissue pulls back harder.
  EXPECT_NEAR(x_of(loop.positions(0), pole) - m.rest_positions[3 * pole], 0.005, 1e-9);
  EXPECT_GT(loop.stats().tool_force[0].norm(), 2 * soft);
  EXPECT_EQ(loop.stats().simulation.solver.kind, SolverKind::ImplicitEuler);
}

TEST(RealtimeLoop, ADeviceGraspsPullsAndReleasesThroughTheCoupling) {
  const SpringModel m = ball();
  RealtimeLoop loop({m}, RealtimeOptions{});
  VirtualClock clock;
  const int pole = extreme_surface_point(m, Vec3::UnitX());
  const Vec3 tip = m.rest_positions.segment<3>(3 * pole);
  // Jaws close on the pole at 0.1 s, pull it 10 mm out by 0.6 s, hold, open at 1.5 s.
  auto device = std::make_shared<ScriptedDevice>(
      std::vector<ScriptedDevice::Keyframe>{{0.0, tip, 0.0},
                                            {0.1, tip, 1.0},
                                            {0.6, tip + Vec3(0.01, 0, 0), 1.0},
                                            {1.5, tip + Vec3(0.01, 0, 0), 0.0}});
  loop.set_device(device);
  loop.run_ticks(1200, clock);
  EXPECT_TRUE(loop.stats().holding);
  const double pulled = x_of(loop.positions(0), pole) - tip.x();
  EXPECT_GT(pulled, 0.003);   // the tissue follows the device...
  EXPECT_LT(pulled, 0.0101);  // ...behind it, held back by the tissue through the coupling
  // The device feels the tissue pull it back, in proportion to how far the coupling stretches.
  const Vec3 f = loop.stats().device_force;
  EXPECT_LT(f.x(), -0.01);
  EXPECT_LE(f.norm(), RealtimeOptions{}.coupling.max_force + 1e-12);
  EXPECT_NEAR(f.norm(), device->last_force().norm(), 1e-12);
  loop.run_ticks(3000, clock);  // jaws open at 1.5 s: the tissue goes back
  EXPECT_FALSE(loop.stats().holding);
  EXPECT_EQ(loop.stats().device_force, Vec3::Zero());
  EXPECT_LT(std::abs(x_of(loop.positions(0), pole) - tip.x()), 5e-4);
}

TEST(RealtimeLoop, JawsClosingOutOfReachHoldNothing) {
  const SpringModel m = ball();
  RealtimeLoop loop({m}, RealtimeOptions{});
  VirtualClock clock;
  const Vec3 far =
      m.rest_positions.segment<3>(3 * extreme_surface_point(m, Vec3::UnitX())) + Vec3(0.05, 0, 0);
  loop.set_device(
      std::make_shared<ScriptedDevice>(std::vector<ScriptedDevice::Keyframe>{{0.0, far, 1.0}}));
  loop.run_ticks(100, clock);
  EXPECT_FALSE(loop.stats().holding);
  EXPECT_LT((loop.positions(0) - m.rest_positions).norm(), 1e-9);
}

namespace {

struct PassivityRun {
  double max_delivered = 0;  // J
  double energy_in = 0;      // J
  double max_force = 0;      // N
};

// A hand presses the grasped pole 5 mm in over 0.5 s, then oscillates it +-2 mm at `hz` for
// 10 s, through `coupling`.
PassivityRun press_and_oscillate(const SpringModel& m, double hz, const VirtualCoupling& coupling) {
  RealtimeOptions o;
  o.coupling = coupling;
  RealtimeLoop loop({m}, o);
  VirtualClock clock;
  const Vec3 tip = m.rest_positions.segment<3>(3 * extreme_surface_point(m, Vec3::UnitX()));
  const HandModel hand;
  auto device = std::make_shared<ScriptedDevice>(
      [tip, hz](double t) {
        const double press = -0.005 * std::min(1.0, t / 0.5);
        const double wave = t > 0.5 ? 0.002 * std::sin(2 * kPi * hz * (t - 0.5)) : 0.0;
        return Vec3(tip + Vec3(press + wave, 0, 0));
      },
      [](double) { return 1.0; }, &hand);
  loop.set_device(device);
  loop.run_ticks(10500, clock);
  EXPECT_TRUE(loop.stats().error.empty()) << loop.stats().error;
  return {device->passivity().max_delivered(), device->passivity().energy_in(),
          device->max_force()};
}

}  // namespace

TEST(RealtimeLoop, TheDefaultCouplingIsPassiveAndTheMeasureCatchesAnUnstableOne) {
  const SpringModel m = ball();
  const VirtualCoupling shipped;
  for (double hz : {5.0, 10.0, 20.0}) {
    const PassivityRun r = press_and_oscillate(m, hz, shipped);
    EXPECT_GT(r.energy_in, 1e-4) << hz << " Hz: the hand did work on the tissue";
    // Never more energy back to the device than it put in (to rounding).
    EXPECT_LE(r.max_delivered, 1e-9) << hz << " Hz";
    EXPECT_LE(r.max_force, shipped.max_force + 1e-12) << hz << " Hz";
  }
  // The negative control: a stiff coupling without damping, past what an explicit force on
  // the grasped patch can carry (K h^2 / m = 10 > 4), with the cap off.
  VirtualCoupling unstable;
  unstable.cap_to_patch = false;
  unstable.damping = 0;
  const std::vector<int> patch = surface_points_near(
      m, m.rest_positions.segment<3>(3 * extreme_surface_point(m, Vec3::UnitX())), 4e-3);
  double patch_mass = 0;
  for (int p : patch) patch_mass += m.mass[p];
  unstable.stiffness = 10 * patch_mass / 1e-6;
  const PassivityRun bad = press_and_oscillate(m, 10.0, unstable);
  EXPECT_GT(bad.max_delivered, 1e-3) << "the measure must catch an unstable coupling";
  EXPECT_LE(bad.max_force, unstable.max_force + 1e-12);
}

namespace {

// A device whose poll takes `cost` of virtual time on every `every`-th tick.
class SlowDevice final : public Device {
 public:
  SlowDevice(VirtualClock& clock, double cost, int every)
      : m_clock(clock), m_cost(cost), m_every(every) {}
  DevicePose poll(double) override {
    if (++m_ticks % m_every == 0) m_clock.advance(m_cost);
    DevicePose p;
    p.position = Vec3(1, 1, 1);  // far from the tissue: it only costs time
    return p;
  }
  void render(const Vec3&) override {}

 private:
  VirtualClock& m_clock;
  double m_cost;
  int m_every, m_ticks = 0;
};

}  // namespace

TEST(RealtimeLoop, LatenessCountsTicksThatEndAfterTheirDeadline) {
  const SpringModel m = ball();
  RealtimeOptions o = quick_options();
  o.lateness_samples = 10000;
  RealtimeLoop loop({m}, o);
  VirtualClock clock;
  loop.set_device(
      std::make_shared<SlowDevice>(clock, 1.3e-3, 10));  // every tenth tick overruns by 0.3 ms
  loop.run_ticks(1000, clock);
  const LatenessReport r = loop.lateness();
  EXPECT_EQ(r.ticks, 1000);
  EXPECT_EQ(r.missed, 100);
  EXPECT_EQ(loop.stats().missed, 100);
  EXPECT_NEAR(r.max, 0.3e-3, 1e-9);
  EXPECT_NEAR(r.p50, -1e-3, 1e-9);  // the others end at once: a whole period early
  EXPECT_NEAR(r.p99, 0.3e-3, 1e-9);
  EXPECT_NEAR(r.period, 1e-3, 1e-15);
}

TEST(RealtimeLoop, LatenessReportPercentiles) {
  std::vector<float> s;
  for (int i = 0; i < 1000; ++i) s.push_back(static_cast<float>(i) * 1e-6f);
  const LatenessReport r = lateness_report(s, 1e-3, 7);
  EXPECT_EQ(r.ticks, 1000);
  EXPECT_EQ(r.missed, 999 + 7);  // all but the first end after their deadline, and 7 were skipped
  EXPECT_NEAR(r.p50, 499e-6, 1e-9);
  EXPECT_NEAR(r.p99, 989e-6, 1e-9);
  EXPECT_NEAR(r.p999, 998e-6, 1e-9);
  EXPECT_NEAR(r.max, 999e-6, 1e-9);
}

TEST(RealtimeLoop, ADeviceThatFailsIsDroppedAndTheSimulationGoesOn) {
  const SpringModel m = ball();
  const Vec3 tip = m.rest_positions.segment<3>(3 * extreme_surface_point(m, Vec3::UnitX()));
  for (int failure = 0; failure < 3; ++failure) {
    RealtimeLoop loop({m}, RealtimeOptions{});
    VirtualClock clock;
    int calls = 0;
    loop.set_device(std::make_shared<CallbackDevice>(
        [&, failure](double t) {
          DevicePose p;
          p.position = tip + Vec3(std::min(t, 0.1) * 0.05, 0, 0);
          p.jaw = 1;
          if (++calls == 150) {
            if (failure == 0) throw std::runtime_error("device unplugged");
            if (failure == 1) p.position.x() = std::nan("");
            if (failure == 2) p.jaw = std::numeric_limits<double>::infinity();
          }
          return p;
        },
        nullptr));
    loop.run_ticks(149, clock);
    EXPECT_TRUE(loop.stats().holding);
    loop.run_ticks(2000, clock);
    const RealtimeStats s = loop.stats();
    EXPECT_FALSE(s.holding) << failure;
    EXPECT_TRUE(s.error.empty()) << failure;
    EXPECT_NE(s.warning.find(failure == 0 ? "device unplugged" : "not a finite number"),
              std::string::npos)
        << s.warning;
    EXPECT_EQ(s.steps, 2149);                                        // it kept stepping
    EXPECT_LT((loop.positions(0) - m.rest_positions).norm(), 1e-3);  // and the tissue went back
    EXPECT_EQ(calls, 150);  // the device was not asked again
  }
}

TEST(RealtimeLoop, ACommandThatFailsIsReportedAndTheLoopGoesOn) {
  const SpringModel m = ball();
  RealtimeLoop loop({m}, RealtimeOptions{});
  VirtualClock clock;
  loop.grasp(m.num_points() + 5, 0.004);
  loop.run_ticks(3, clock);
  EXPECT_NE(loop.stats().warning.find("is not a surface point"), std::string::npos)
      << loop.stats().warning;
  EXPECT_EQ(loop.stats().steps, 3);
  EXPECT_THROW(loop.positions(1), InputError);
}

TEST(CommandQueue, EveryItemFromEveryProducerArrivesOnceInItsOrder) {
  CommandQueue<long> q(64);
  constexpr int kProducers = 3;
  constexpr long kItems = 20000;
  std::vector<std::thread> producers;
  for (int p = 0; p < kProducers; ++p)
    producers.emplace_back([&q, p] {
      for (long i = 0; i < kItems; ++i)
        while (!q.push(p * kItems + i))
          std::this_thread::yield();  // full: the producer waits, never the consumer
    });
  std::vector<long> next(kProducers, 0);
  long received = 0, item = 0;
  while (received < kProducers * kItems)
    if (q.pop(item)) {
      const int p = static_cast<int>(item / kItems);
      ASSERT_EQ(item % kItems, next[p]) << "producer " << p;
      ++next[p];
      ++received;
    }
  for (auto& t : producers) t.join();
  EXPECT_FALSE(q.pop(item));
}

TEST(CommandQueue, AFullQueueRefusesInsteadOfWaiting) {
  CommandQueue<int> q(4);
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(q.push(i));
  EXPECT_FALSE(q.push(99));
  int v = -1;
  EXPECT_TRUE(q.pop(v));
  EXPECT_EQ(v, 0);
  EXPECT_TRUE(q.push(4));
}

TEST(TripleBuffer, AReaderGetsTheLatestValueAndSaysWhetherItIsNew) {
  TripleBuffer<int> b(0);
  int v = -1;
  EXPECT_FALSE(b.read(v));
  EXPECT_EQ(v, 0);
  for (int i = 1; i <= 3; ++i) {
    b.back() = i;
    b.publish();
  }
  EXPECT_TRUE(b.read(v));
  EXPECT_EQ(v, 3);
  EXPECT_FALSE(b.read(v));
  EXPECT_EQ(v, 3);
}

// The loop on its own thread, a render thread reading positions at 60 Hz and a thread sending
// commands, all at once (ThreadSanitizer's test). Asserts only what must hold however fast
// the machine is.
TEST(RealtimeLoop, RunsOnItsThreadWhileOthersReadAndCommand) {
  const SpringModel m = ball();
  RealtimeOptions o = quick_options();
  o.lateness_samples = 100000;
  RealtimeLoop loop({m, m}, o);
  const int pole = extreme_surface_point(m, Vec3::UnitX());
  loop.start();
  std::atomic<bool> done{false};
  std::atomic<long> frames{0};
  std::thread render([&] {
    Eigen::VectorXd x;
    while (!done) {
      for (int i = 0; i < loop.models(); ++i) {
        loop.positions(i, x);
        EXPECT_EQ(x.size(), m.rest_positions.size());
        EXPECT_TRUE(x.allFinite());
      }
      (void)loop.stats();
      ++frames;
      std::this_thread::sleep_for(std::chrono::microseconds(16667));
    }
  });
  std::thread commands([&] {
    for (int k = 0; k < 40 && !done; ++k) {
      if (k % 10 == 0) loop.grasp(pole, 0.004);
      loop.steer(Vec3(0.0002 * (k % 10), 0, 0));
      if (k % 10 == 9) loop.release();
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });
  commands.join();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while ((loop.stats().steps < 300 || frames < 3) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  done = true;
  render.join();
  loop.stop();
  EXPECT_GE(loop.stats().steps, 300) << "the loop stalled";
  EXPECT_FALSE(loop.running());
  EXPECT_EQ(loop.lateness().ticks, loop.stats().steps);
  EXPECT_TRUE(loop.stats().error.empty());
}
