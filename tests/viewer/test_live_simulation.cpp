// The viewer's simulation thread, without a window: tools and settings sent to it take effect
// between steps, and its published positions follow.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "interact/interaction.hpp"
#include "mesh/icosphere.hpp"
#include "model/surface_model.hpp"
#include "viewer/live_simulation.hpp"

using namespace medspring;

namespace {

// Waits (up to 20 s of wall time, generous for a loaded machine) until `steps` more steps ran.
void run_steps(const LiveSimulation& live, long steps) {
  const long until = live.stats().steps + steps;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (live.stats().steps < until && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  ASSERT_GE(live.stats().steps, until) << "the simulation thread stalled";
}

}  // namespace

TEST(LiveSimulation, ANipSteeredByHandPullsBothModelsAndReleaseLetsThemBack) {
  const SpringModel m = build_surface_model(make_icosphere(2, 30.0));
  SimulationOptions o;
  o.solver.iterations = 2;
  LiveSimulation live({m, m}, o, 1000);
  ASSERT_EQ(live.models(), 2);
  const int pole = extreme_surface_point(m, Vec3::UnitX());
  live.nip(pole, 0.004);
  live.steer(Vec3(0.008, 0, 0));
  run_steps(live, 200);
  for (int i = 0; i < 2; ++i) {
    const Eigen::VectorXd x = live.positions(i);
    EXPECT_NEAR(x[3 * pole] - m.rest_positions[3 * pole], 0.008, 1e-9) << "model " << i;
    ASSERT_GT(live.stats().tool_force.size(), static_cast<size_t>(i));
    EXPECT_LT(live.stats().tool_force[i].x(), -1e-3);  // the tissue pulls the forceps back
  }
  live.release();
  run_steps(live, 3000);
  EXPECT_GT(live.stats().rate_hz, 0);  // measured over half-second windows
  EXPECT_LT(std::abs(live.positions(0)[3 * pole] - m.rest_positions[3 * pole]), 5e-4);
}

TEST(LiveSimulation, PauseStepAndResetDoWhatTheySay) {
  const SpringModel m = build_surface_model(make_icosphere(2, 30.0));
  LiveSimulation live({m}, SimulationOptions{}, 1000);
  live.push(extreme_surface_point(m, Vec3::UnitZ()), 0.01, Vec3(0, 0, -0.5));
  run_steps(live, 100);
  live.set_paused(true);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const long paused_at = live.stats().steps;
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(live.stats().steps, paused_at);
  live.step_once();
  run_steps(live, 1);
  EXPECT_EQ(live.stats().steps, paused_at + 1);
  EXPECT_GT((live.positions(0) - m.rest_positions).norm(), 1e-4);  // the push moved it
  live.reset();
  live.set_paused(false);
  run_steps(live, 5);
  EXPECT_LT((live.positions(0) - m.rest_positions).norm(), 1e-6);  // rest, tools dropped
}

TEST(LiveSimulation, NewParametersKeepTheMotionAndTheTools) {
  const SpringModel m = build_surface_model(make_icosphere(2, 30.0));
  LiveSimulation live({m}, SimulationOptions{}, 1000);
  const int pole = extreme_surface_point(m, Vec3::UnitX());
  live.nip(pole, 0.004);
  live.steer(Vec3(0.005, 0, 0));
  run_steps(live, 100);
  const double soft = live.stats().tool_force[0].norm();
  std::array<double, kSpringFamilies> k, c;
  k.fill(4.0);
  c.fill(1.0);
  live.set_family_factors(k, c);
  live.set_solver(SolverKind::ImplicitEuler, 5, 1e-3);
  run_steps(live, 300);
  // Still held where the hand put it, and four times stiffer tissue pulls back harder.
  EXPECT_NEAR(live.positions(0)[3 * pole] - m.rest_positions[3 * pole], 0.005, 1e-9);
  EXPECT_GT(live.stats().tool_force[0].norm(), 2 * soft);
  EXPECT_EQ(live.options().solver.kind, SolverKind::ImplicitEuler);
}
