// A Simulation's saved state (for checkpoints): with a grasp holding and steered, a probe in
// contact and a force ramping, a copy restored from it steps on bit for bit as the original;
// a state that does not fit (other tools, another model) is refused and changes nothing.
#include <gtest/gtest.h>

#include <cstring>

#include "expect_input_error.hpp"
#include "medspring/core/error.hpp"
#include "medspring/interact/simulation.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/model/surface_model.hpp"
#include "model/clustered_ball.hpp"

using namespace medspring;
using medspring::test::expect_input_error;

namespace {

const SpringModel& ball(int level = 2) {
  static const SpringModel m2 = build_surface_model(make_icosphere(2, 30.0));
  static const SpringModel m3 = build_surface_model(make_icosphere(3, 30.0));
  return level == 2 ? m2 : m3;
}

struct Tools {
  std::shared_ptr<Grasp> grasp;
  std::shared_ptr<Probe> probe;
  std::shared_ptr<RegionForce> force;
};

// The same tools each time: a grasp at the left pole pulled out, a probe pressing in from the
// front, a force ramping on the top.
Tools add_tools(Simulation& sim) {
  const SpringModel& m = sim.model();
  Tools t;
  Path pull{{0.0, 0.03}, {Vec3::Zero(), Vec3(0.006, 0, 0.002)}};
  t.grasp =
      std::make_shared<Grasp>(surface_points_near(m, Vec3(0.03, 0, 0), 0.008), pull, 0.002, 1e300);
  t.probe = std::make_shared<Probe>(Path{{0.0, 0.03}, {Vec3(0, -0.036, 0), Vec3(0, -0.026, 0)}},
                                    0.005, 0.0, 1e300);
  t.force = std::make_shared<RegionForce>(surface_points_near(m, Vec3(0, 0, 0.03), 0.01),
                                          Vec3(0, 0, -0.3), 0.0, 1e300, 0.05);
  sim.add(t.grasp);
  sim.add(t.probe);
  sim.add(t.force);
  return t;
}

void expect_bitwise_equal(const Eigen::VectorXd& a, const Eigen::VectorXd& b, const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  EXPECT_EQ(std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<size_t>(a.size())), 0)
      << what << " differ";
}

void expect_same(const Simulation& a, const Simulation& b) {
  expect_bitwise_equal(a.state().x, b.state().x, "positions");
  expect_bitwise_equal(a.state().v, b.state().v, "velocities");
  EXPECT_EQ(std::memcmp(&a.state().time, &b.state().time, sizeof(double)), 0);
  const Vec3 fa = a.tool_force(), fb = b.tool_force();
  EXPECT_EQ(std::memcmp(fa.data(), fb.data(), sizeof(double) * 3), 0);
  EXPECT_EQ(a.recovered_steps(), b.recovered_steps());
  for (size_t k = 0; k < a.tools().size(); ++k)
    EXPECT_EQ(a.tools()[k]->points(), b.tools()[k]->points()) << k;
}

SimulationOptions options(SolverKind kind, double dt = 1e-3) {
  SimulationOptions o;
  o.solver.kind = kind;
  o.solver.iterations = 6;
  o.dt = dt;
  return o;
}

class StateRoundTrip : public ::testing::TestWithParam<SolverKind> {};

}  // namespace

TEST_P(StateRoundTrip, RestoredCopyStepsOnBitForBit) {
  const SpringModel& m = ball();
  const SimulationOptions o = options(GetParam());
  Simulation a(m, o);
  const Tools ta = add_tools(a);
  for (int k = 0; k < 25; ++k) a.step();
  ta.grasp->steer(Vec3(0.004, 0.001, 0.0));  // a hand on the forceps from now on
  for (int k = 0; k < 5; ++k) a.step();
  ASSERT_TRUE(ta.grasp->holding());
  ASSERT_FALSE(ta.probe->points().empty()) << "the probe should be in contact";

  // Through text, as a checkpoint file holds it.
  const nlohmann::json saved = nlohmann::json::parse(a.save_state().dump());
  Simulation b(m, o);
  add_tools(b);
  b.restore_state(saved, "state");
  EXPECT_EQ(b.save_state(), a.save_state());
  expect_same(a, b);
  for (int k = 0; k < 40; ++k) {
    a.step();
    b.step();
  }
  expect_same(a, b);
  EXPECT_EQ(b.save_state(), a.save_state());
}

INSTANTIATE_TEST_SUITE_P(Solvers, StateRoundTrip,
                         ::testing::Values(SolverKind::Projective, SolverKind::SymplecticEuler,
                                           SolverKind::ImplicitEuler),
                         [](const auto& info) { return std::string(solver_name(info.param)); });

TEST(SimulationState, AClusteredModelStepsOnBitForBitWithItsClustersRotations) {
  // The projective solver fits each step's cluster rotations by Newton steps from the last
  // step's (SimState::cluster_rotations): the checkpoint must carry them. Without them the
  // restored run fits afresh, and its bits part from the original's.
  Eigen::VectorXd x;
  const SpringModel m = test::clustered_ball(3, x, 0.0, 2);
  for (GlobalStep g : {GlobalStep::Direct, GlobalStep::Chebyshev}) {
    SimulationOptions o = options(SolverKind::Projective);
    o.solver.global_step = g;
    o.solver.tolerance = 5e-6;
    Simulation a(m, o);
    a.add(std::make_shared<RegionForce>(surface_points_near(m, Vec3(0, 0, 0.03), 0.01),
                                        Vec3(0.2, 0, -0.3), 0.0, 1e300, 0.05));
    for (int k = 0; k < 30; ++k) a.step();
    ASSERT_EQ(a.state().cluster_rotations.size(), 4);
    const nlohmann::json saved = nlohmann::json::parse(a.save_state().dump());
    nlohmann::json without = saved;
    without.erase("cluster_rotations");
    auto restored = [&](const nlohmann::json& j) {
      auto sim = std::make_unique<Simulation>(m, o);
      sim->add(std::make_shared<RegionForce>(surface_points_near(m, Vec3(0, 0, 0.03), 0.01),
                                             Vec3(0.2, 0, -0.3), 0.0, 1e300, 0.05));
      sim->restore_state(j, "state");
      return sim;
    };
    nlohmann::json older = without;  // a checkpoint from before the clusters' name
    older["frame_rotations"] = saved["cluster_rotations"];
    auto b = restored(saved), c = restored(without), d = restored(older);
    for (int k = 0; k < 20; ++k) {
      a.step();
      b->step();
      c->step();
      d->step();
    }
    expect_same(a, *b);
    expect_same(a, *d);
    EXPECT_NE(std::memcmp(a.state().x.data(), c->state().x.data(),
                          sizeof(double) * static_cast<size_t>(m.rest_positions.size())),
              0)
        << global_step_name(g) << ": a fit afresh should differ in the last bits";
  }
}

TEST(SimulationState, KeepsTheGuardsSubstepLevel) {
  // Symplectic Euler at a step past its bound: split up front, the split kept in the state.
  const SpringModel& m = ball();
  const SimulationOptions o = options(SolverKind::SymplecticEuler, 4 * stable_step_bound(m));
  Simulation a(m, o);
  add_tools(a);
  for (int k = 0; k < 10; ++k) a.step();
  const nlohmann::json saved = a.save_state();
  EXPECT_GT(saved["base_parts"].get<int>(), 1);
  Simulation b(m, o);
  add_tools(b);
  b.restore_state(saved, "state");
  for (int k = 0; k < 10; ++k) {
    a.step();
    b.step();
  }
  expect_same(a, b);
}

TEST(SimulationState, StateThatDoesNotFitIsRefusedAndChangesNothing) {
  const SpringModel& m = ball();
  const SimulationOptions o = options(SolverKind::Projective);
  Simulation a(m, o);
  add_tools(a);
  for (int k = 0; k < 10; ++k) a.step();
  const nlohmann::json saved = a.save_state();

  Simulation fewer(m, o);
  fewer.add(std::make_shared<Probe>(Path{{0.0}, {Vec3(0, -0.036, 0)}}, 0.005, 0.0, 1e300));
  const nlohmann::json untouched = fewer.save_state();
  expect_input_error([&] { fewer.restore_state(saved, "ck.json"); },
                     {"ck.json.tools", "tools differ"});
  EXPECT_EQ(fewer.save_state(), untouched);

  // The same number of tools in another order: the second is not a probe.
  Simulation swapped(m, o);
  Tools t = add_tools(swapped);
  swapped.clear_tools();
  swapped.add(t.grasp);
  swapped.add(t.force);
  swapped.add(t.probe);
  const nlohmann::json before = swapped.save_state();
  expect_input_error([&] { swapped.restore_state(saved, "ck.json"); },
                     {"ck.json.tools[1]", "state of a \"probe\", not of a force"});
  EXPECT_EQ(swapped.save_state(), before);

  Simulation other(ball(3), o);
  add_tools(other);
  expect_input_error([&] { other.restore_state(saved, "ck.json"); }, {"ck.json.x", "expected"});

  nlohmann::json bad = saved;
  bad["tools"][0]["grasped_at"]["base64"] = "???";
  Simulation c(m, o);
  add_tools(c);
  expect_input_error([&] { c.restore_state(bad, "ck.json"); },
                     {"ck.json.tools[0].grasped_at", "base64"});
  bad = saved;
  bad["time"] = 0.5;
  expect_input_error([&] { c.restore_state(bad, "ck.json"); }, {"ck.json.time", "exact number"});
}
