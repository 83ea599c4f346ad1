// Tools on a surface model: forces, grasps, release and the probe, their reaction forces, the
// return springs bringing the tissue back, stability with stiff internal springs, and the
// guard that catches an unstable explicit step.
#include <gtest/gtest.h>

#include <cmath>

#include "medspring/core/error.hpp"
#include "medspring/interact/simulation.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/model/spring_forces.hpp"
#include "medspring/model/surface_model.hpp"
#include "model/clustered_ball.hpp"
#include "model/stiff_interior.hpp"

using namespace medspring;

namespace {

SpringModel sphere_model(int level = 2) {
  return build_surface_model(make_icosphere(level, 30.0));
}

SimulationOptions options(SolverKind kind, double dt = 1e-3) {
  SimulationOptions o;
  o.solver.kind = kind;
  o.dt = dt;
  return o;
}

double rms_from_rest(const Simulation& sim) {
  const auto& m = sim.model();
  double sq = 0;
  for (int i = 0; i < m.surface_points; ++i)
    sq += (sim.state().x.segment<3>(3 * i) - m.rest_positions.segment<3>(3 * i)).squaredNorm();
  return std::sqrt(sq / m.surface_points);
}

// Positions after 100 steps of 1 ms under `force` on `points` (ramped over 20 ms), with the
// implicit solver's inner tolerances tight enough to serve as a converged reference.
Eigen::VectorXd pushed_for_100_steps(const SpringModel& m, SolverKind kind, int iterations,
                                     const std::vector<int>& points, const Vec3& force) {
  SimulationOptions o = options(kind);
  o.solver.iterations = iterations;
  o.solver.cg_tolerance = 1e-12;
  o.solver.cg_iterations = 2000;
  o.solver.newton_tolerance = 1e-12;
  Simulation sim(m, o);
  sim.add(std::make_shared<RegionForce>(points, force, 0, 1, 0.02));
  for (int k = 0; k < 100; ++k) sim.step();
  return sim.state().x;
}

}  // namespace

TEST(Interactions, RegionForceReactsWithTheOppositeForce) {
  const SpringModel m = sphere_model();
  Simulation sim(m, options(SolverKind::Projective));
  const Vec3 top(0, 0, 0.03);
  auto pts = surface_points_near(m, top, 0.01);
  EXPECT_GT(pts.size(), 3u);
  sim.add(std::make_shared<RegionForce>(pts, Vec3(0, 0, -0.5), 0.0, 1.0, 0.0));
  sim.step();
  EXPECT_LT((sim.tool_force() - Vec3(0, 0, 0.5)).norm(), 1e-12);
  for (int k = 0; k < 300; ++k) sim.step();
  // The top went down.
  EXPECT_LT(sim.state().x[3 * pts.front() + 2], 0.03 - 1e-3);
}

TEST(Interactions, GraspCarriesThePointsAlongThePathAndReleaseLetsThemGoBack) {
  for (SolverKind kind :
       {SolverKind::ImplicitEuler, SolverKind::Projective, SolverKind::SymplecticEuler}) {
    const SpringModel m = sphere_model();
    Simulation sim(m, options(kind));
    const auto pts = surface_points_near(m, Vec3(0.03, 0, 0), 0.006);
    Path path;
    path.times = {0.0, 0.2};
    path.offsets = {Vec3::Zero(), Vec3(0.008, 0, 0)};  // pull 8 mm outward over 0.2 s
    auto grasp = std::make_shared<Grasp>(pts, path, 0.0, 0.5);
    sim.add(grasp);
    for (int k = 0; k < 300; ++k) sim.step();
    // Held exactly where the path says.
    for (int i : pts)
      EXPECT_LT((sim.state().x.segment<3>(3 * i) -
                 (m.rest_positions.segment<3>(3 * i) + Vec3(0.008, 0, 0)))
                    .norm(),
                1e-9);
    // Pulling outward: the tissue pulls the forceps back inward.
    EXPECT_LT(sim.tool_force().x(), -0.01) << solver_name(kind);
    EXPECT_LT(std::abs(sim.tool_force().y()) + std::abs(sim.tool_force().z()),
              0.2 * std::abs(sim.tool_force().x()));
    // Release at 0.5 s; the return springs bring the surface back to rest.
    for (int k = 0; k < 4000; ++k) sim.step();
    EXPECT_LT(rms_from_rest(sim), 1e-4) << solver_name(kind) << ": back within 0.1 mm RMS";
    EXPECT_EQ(grasp->reaction(), Vec3::Zero());
  }
}

TEST(Interactions, ASteeredGraspHoldsThePointsWhereTheHandPutsThem) {
  // The viewer's drag (and a haptic device): the jaws follow the hand, not a path.
  const SpringModel m = sphere_model();
  Simulation sim(m, options(SolverKind::Projective));
  const auto pts = surface_points_near(m, Vec3(0.03, 0, 0), 0.006);
  auto grasp = std::make_shared<Grasp>(pts, Path{{0.0}, {Vec3::Zero()}}, 0.0, 1e300);
  sim.add(grasp);
  sim.step();
  grasp->steer(Vec3(0, 0.005, 0));
  for (int k = 0; k < 50; ++k) sim.step();
  for (int i : pts)
    EXPECT_LT(
        (sim.state().x.segment<3>(3 * i) - (m.rest_positions.segment<3>(3 * i) + Vec3(0, 0.005, 0)))
            .norm(),
        1e-9);
  EXPECT_LT(sim.tool_force().y(), -0.001);  // the tissue pulls back
  Vec3 centroid = Vec3::Zero();
  for (int i : pts) centroid += m.rest_positions.segment<3>(3 * i);
  EXPECT_LT(
      (grasp->jaw_position(sim.state().time) - (centroid / pts.size() + Vec3(0, 0.005, 0))).norm(),
      1e-12);
}

TEST(Interactions, GraspReactionBalancesTheTissueAtRest) {
  // Held still after the pull, the forceps' force equals the tissue's elastic pull on the
  // grasped points.
  const SpringModel m = sphere_model();
  Simulation sim(m, options(SolverKind::ImplicitEuler));
  const auto pts = surface_points_near(m, Vec3(0.03, 0, 0), 0.006);
  Path path;
  path.times = {0.0, 0.1};
  path.offsets = {Vec3::Zero(), Vec3(0.005, 0, 0)};
  sim.add(std::make_shared<Grasp>(pts, path, 0.0, 100.0));
  for (int k = 0; k < 3000; ++k) sim.step();
  Eigen::VectorXd f = Eigen::VectorXd::Zero(sim.state().x.size());
  add_elastic_forces(m, sim.state().x, f);
  Vec3 pull = Vec3::Zero();
  for (int i : pts) pull += f.segment<3>(3 * i);
  EXPECT_LT((sim.tool_force() - pull).norm(), 1e-3 * pull.norm() + 1e-6);
}

TEST(Interactions, ProbeNeverLetsPointsInsideAndIsPushedBack) {
  for (SolverKind kind : {SolverKind::ImplicitEuler, SolverKind::Projective}) {
    const SpringModel m = sphere_model(3);
    Simulation sim(m, options(kind));
    const double r = 0.008;
    Path centre;
    centre.times = {0.0, 0.3};
    centre.offsets = {Vec3(0, 0, 0.03 + r + 0.002), Vec3(0, 0, 0.03 + r - 0.006)};  // press 6 mm in
    auto probe = std::make_shared<Probe>(centre, r, 0.0, 10.0);
    sim.add(probe);
    for (int k = 0; k < 600; ++k) {
      sim.step();
      const Vec3 c = probe->center(sim.state().time);
      for (int i = 0; i < m.surface_points; ++i)
        ASSERT_GE((sim.state().x.segment<3>(3 * i) - c).norm(), r - 1e-9)
            << solver_name(kind) << " step " << k;
    }
    EXPECT_GT(probe->points().size(), 2u);
    EXPECT_GT(sim.tool_force().z(), 0.01) << solver_name(kind);  // the tissue pushes the probe up
  }
}

TEST(Stability, StiffInternalSpringsAreStableAtSixtyHertzWithImplicitSolvers) {
  const SpringModel m = test::stiff_interior_model();
  for (SolverKind kind : {SolverKind::ImplicitEuler, SolverKind::Projective}) {
    Simulation sim(m, options(kind, 1.0 / 60.0));
    const auto pts = surface_points_near(m, Vec3(0, 0, 0.03), 0.012);
    sim.add(std::make_shared<RegionForce>(pts, Vec3(0, 0, -3.0), 0.0, 1.0, 0.1));
    double max_ke = 0;
    for (int k = 0; k < 180; ++k) {
      const StepReport r = sim.step();
      EXPECT_EQ(r.substeps, 1) << solver_name(kind);
      max_ke = std::max(max_ke, r.kinetic_energy);
    }
    EXPECT_TRUE(sim.state().x.allFinite());
    EXPECT_LT(max_ke, 1.0) << solver_name(kind);
    EXPECT_EQ(sim.recovered_steps(), 0);
  }
}

TEST(Stability, SymplecticEulerReportsItsBoundAndTheGuardCatchesBlowUps) {
  const SpringModel m = test::stiff_interior_model();
  const double bound = stable_step_bound(m);
  EXPECT_LT(bound, 1.0 / 60.0);
  EXPECT_GT(bound, 1e-5);
  // Below the bound it runs; at 1/60 s the guard subdivides or stops it, never NaN.
  Simulation ok(m, options(SolverKind::SymplecticEuler, 0.5 * bound));
  ok.state().v.setConstant(0.01);
  for (int k = 0; k < 1000; ++k) ok.step();
  EXPECT_EQ(ok.recovered_steps(), 0);
  // Above the bound, each step is split up front into the fewest equal substeps it allows.
  Simulation split(m, options(SolverKind::SymplecticEuler, 2.5 * bound));
  EXPECT_EQ(split.step().substeps, 3);
  Simulation fast(m, options(SolverKind::SymplecticEuler, 1.0 / 60.0));
  fast.state().v.setConstant(0.01);
  try {
    for (int k = 0; k < 60; ++k) fast.step();
    EXPECT_GT(fast.recovered_steps(), 0);
  } catch (const SimulationError& e) {
    EXPECT_NE(std::string(e.what()).find("unstable"), std::string::npos);
  }
  EXPECT_TRUE(fast.state().x.allFinite());
}

TEST(Stability, BadStepIsRefused) {
  const SpringModel m = sphere_model(1);
  EXPECT_THROW(Simulation(m, options(SolverKind::Projective, 0.0)), InputError);
  EXPECT_THROW(Simulation(m, options(SolverKind::Projective, -1e-3)), InputError);
  SpringModel bad = m;
  bad.springs[0].stiffness = -5;
  EXPECT_THROW(Simulation(bad, options(SolverKind::Projective)), InputError);
}

TEST(Determinism, SameInputSameBits) {
  const SpringModel m = sphere_model();
  auto run = [&](SolverKind kind) {
    Simulation sim(m, options(kind));
    sim.add(std::make_shared<RegionForce>(surface_points_near(m, Vec3(0, 0.03, 0), 0.01),
                                          Vec3(0, -0.4, 0), 0, 1, 0.05));
    for (int k = 0; k < 200; ++k) sim.step();
    return sim.state().x;
  };
  for (SolverKind kind :
       {SolverKind::SymplecticEuler, SolverKind::ImplicitEuler, SolverKind::Projective})
    EXPECT_EQ(run(kind), run(kind)) << solver_name(kind);
}

namespace {
// Positions after `steps` steps of `m` pushed near its top, with `o` on `threads`.
Eigen::VectorXd pushed_on_threads(const SpringModel& m, SimulationOptions o, int threads,
                                  int steps) {
  o.solver.threads = threads;
  Simulation sim(m, o);
  sim.add(std::make_shared<RegionForce>(surface_points_near(m, Vec3(0, 0.03, 0), 0.01),
                                        Vec3(0, -0.4, 0), 0, 1, 0.01));
  for (int k = 0; k < steps; ++k) sim.step();
  return sim.state().x;
}
}  // namespace

TEST(Determinism, TheThreadCountDoesNotChangeTheBits) {
  // Large enough (10242 points) that the spring loops and the factor's solve both split work.
  const SpringModel m = sphere_model(5);
  for (SolverKind kind : {SolverKind::SymplecticEuler, SolverKind::Projective}) {
    const Eigen::VectorXd one = pushed_on_threads(m, options(kind), 1, 5);
    EXPECT_GT((one - m.rest_positions).norm(), 0) << solver_name(kind);
    EXPECT_EQ(one, pushed_on_threads(m, options(kind), 2, 5)) << solver_name(kind);
  }
}

TEST(Determinism, TheThreadCountTheSolverChoosesDoesNotChangeTheBits) {
  // 40962 points: the residual's loops split, so the solver times one thread against all cores
  // (SolverOptions::threads 0) over its first 20 steps and switches between them as it does.
  const SpringModel m = sphere_model(6);
  SimulationOptions o = options(SolverKind::Projective);
  o.solver.global_step = GlobalStep::Chebyshev;
  const Eigen::VectorXd one = pushed_on_threads(m, o, 1, 24);
  EXPECT_GT((one - m.rest_positions).norm(), 0);
  EXPECT_EQ(one, pushed_on_threads(m, o, 0, 24));
}

TEST(Convergence, ProjectiveApproachesImplicitEulerWithIterations) {
  // Both minimise the same incremental potential when dampers are isotropic. The load is
  // moderate: under a dent deep enough to invert the surface's curvature, the angular
  // springs' energy (|d| - L)^2 has other minima, and the two methods may settle in
  // different ones.
  SpringModel m = sphere_model();
  m.damper_mode = DamperMode::Isotropic;
  auto run = [&](SolverKind kind, int iterations) {
    return pushed_for_100_steps(m, kind, iterations, surface_points_near(m, Vec3(0, 0, 0.03), 0.01),
                                Vec3(0, 0, -0.15));
  };
  const Eigen::VectorXd reference = run(SolverKind::ImplicitEuler, 30);
  const Eigen::VectorXd start = m.rest_positions;
  const double motion = (reference - start).norm();
  const double e2 = (run(SolverKind::Projective, 2) - reference).norm() / motion;
  const double e5 = (run(SolverKind::Projective, 5) - reference).norm() / motion;
  const double e10 = (run(SolverKind::Projective, 10) - reference).norm() / motion;
  EXPECT_LT(e5, e2);
  EXPECT_LT(e10, e5);
  EXPECT_LT(e10, 1e-6);  // at the benchmark's 10 iterations: a millionth of the motion
}

TEST(ClusteredSprings, TheSolversKernelsApplyTheReferenceForces) {
  // One undamped symplectic step from rest velocity: v = dt f / m, f the reference forces.
  Eigen::VectorXd x;
  SpringModel m = test::clustered_ball(7, x, 3e-3);
  for (Spring& s : m.springs) s.damping = 0;
  m.point_damping.setZero();
  SimState state;
  state.x = x;
  state.v = Eigen::VectorXd::Zero(x.size());
  SolverOptions o;
  o.kind = SolverKind::SymplecticEuler;
  const double dt = 1e-6;
  make_solver(m, o)->step(state, {}, dt);
  Eigen::VectorXd f = Eigen::VectorXd::Zero(x.size());
  add_elastic_forces(m, x, f);
  for (int i = 0; i < m.num_points(); ++i)
    EXPECT_LT((m.mass[i] * state.v.segment<3>(3 * i) / dt - f.segment<3>(3 * i)).norm(),
              1e-9 * (1 + f.norm()))
        << i;
}

TEST(ClusteredSprings, ProjectiveApproachesImplicitEuler) {
  // A push that swings the surface about the centre: the cluster's rotation matters.
  Eigen::VectorXd x;
  SpringModel m = test::clustered_ball(8, x, 0.0, 2);
  m.damper_mode = DamperMode::Isotropic;
  auto run = [&](SolverKind kind, int iterations) {
    return pushed_for_100_steps(
        m, kind, iterations, surface_points_near(m, Vec3(0, 0, 0.03), 0.012), Vec3(0.3, 0, -0.1));
  };
  const Eigen::VectorXd reference = run(SolverKind::ImplicitEuler, 30);
  const double motion = (reference - m.rest_positions).norm();
  EXPECT_GT(motion, 1e-3);
  const double e2 = (run(SolverKind::Projective, 2) - reference).norm() / motion;
  const double e10 = (run(SolverKind::Projective, 10) - reference).norm() / motion;
  const double e40 = (run(SolverKind::Projective, 40) - reference).norm() / motion;
  // The same answer: the cluster's rotation only slows convergence (measured 3e-2, 1.6e-4, 1.2e-7).
  EXPECT_LT(e10, e2);
  EXPECT_LT(e10, 1e-3);
  EXPECT_LT(e40, 1e-6);
}
