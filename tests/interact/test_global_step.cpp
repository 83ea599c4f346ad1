// The projective solver's two global steps: the prefactored Cholesky solve and one Jacobi sweep
// per iteration with Chebyshev's acceleration. The sweep must reach implicit Euler's answer,
// hold grasped points, give the same bits whatever the thread count, and `auto` must take it
// only where it converges fast.
#include <gtest/gtest.h>

#include <functional>

#include "medspring/core/error.hpp"
#include "medspring/interact/simulation.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/model/spring_forces.hpp"
#include "medspring/model/surface_model.hpp"
#include "medspring/scenario/scenario.hpp"
#include "model/clustered_ball.hpp"
#include "model/stiff_interior.hpp"

using namespace medspring;

namespace {

SpringModel sphere_model(int level) {
  SpringModel m = build_surface_model(make_icosphere(level, 30.0));
  m.damper_mode = DamperMode::Isotropic;  // both solvers then minimise the same potential
  return m;
}

SimulationOptions options(SolverKind kind, GlobalStep global, int iterations, double dt = 1e-3) {
  SimulationOptions o;
  o.solver.kind = kind;
  o.solver.global_step = global;
  o.solver.iterations = iterations;
  o.solver.cg_tolerance = 1e-12;
  o.solver.cg_iterations = 2000;
  o.solver.newton_tolerance = 1e-12;
  o.dt = dt;
  return o;
}

// Positions after `steps` steps under a push on the +z pole (ramped over 20 ms).
Eigen::VectorXd pushed(const SpringModel& m, const SimulationOptions& o, const Vec3& force,
                       int steps = 100) {
  Simulation sim(m, o);
  sim.add(std::make_shared<RegionForce>(surface_points_near(m, Vec3(0, 0, 0.03), 0.01), force, 0, 1,
                                        0.02));
  for (int k = 0; k < steps; ++k) sim.step();
  EXPECT_EQ(sim.recovered_steps(), 0);
  return sim.state().x;
}

// The hybrid's atom and spokes in miniature: one cluster, its spokes 100x the surface's stiffness.
SpringModel stiff_clustered_ball() {
  Eigen::VectorXd x;
  SpringModel m = test::clustered_ball(7, x, 0.0, 2);
  m.damper_mode = DamperMode::Isotropic;
  for (Spring& s : m.springs)
    if (s.cluster >= 0) s.stiffness *= 10;
  return m;
}

// Positions after 120 projective steps under a push ramped over 0.2 s, with `forget` applied
// to the state before each step (a part of the first guess switched off); the iterations they
// took into `its`. Every step leaves its acceleration for the next.
Eigen::VectorXd ramped_push(const SpringModel& m, GlobalStep g, int iterations, double tolerance,
                            const std::function<void(SimState&)>& forget, long* its = nullptr) {
  SimulationOptions o = options(SolverKind::Projective, g, iterations);
  o.solver.tolerance = tolerance;
  Simulation sim(m, o);
  sim.add(std::make_shared<RegionForce>(surface_points_near(m, Vec3(0, 0, 0.03), 0.01),
                                        Vec3(0.15, 0, -0.1), 0, 1, 0.2));
  long done = 0;
  for (int k = 0; k < 120; ++k) {
    forget(sim.state());
    done += sim.step().solver.iterations;
    EXPECT_EQ(sim.state().acceleration.size(), m.rest_positions.size());
  }
  if (its) *its = done;
  return sim.state().x;
}

}  // namespace

TEST(GlobalStep, ChebyshevApproachesImplicitEulerWithIterations) {
  // A load that dents the pole without turning it inside out: beyond that the angular springs'
  // energy has several minima, and any two solvers may settle in different ones.
  const SpringModel m = sphere_model(3);
  const Vec3 force(0, 0, -0.08);
  const Eigen::VectorXd reference =
      pushed(m, options(SolverKind::ImplicitEuler, GlobalStep::Auto, 30), force);
  const double motion = (reference - m.rest_positions).norm();
  ASSERT_GT(motion, 1e-3);
  auto error = [&](GlobalStep g, int iterations) {
    return (pushed(m, options(SolverKind::Projective, g, iterations), force) - reference).norm() /
           motion;
  };
  const double e3 = error(GlobalStep::Chebyshev, 3), e10 = error(GlobalStep::Chebyshev, 10),
               e40 = error(GlobalStep::Chebyshev, 40);
  EXPECT_LT(e10, e3);
  EXPECT_LT(e40, e10);
  EXPECT_LT(e40, 1e-8);
  // At the benchmark's 10 iterations, a few millionths of the motion (measured 2.5e-6; the
  // factor's is 1.4e-7).
  EXPECT_LT(e10, 1e-5);
}

TEST(GlobalStep, ChebyshevHoldsFixedPointsAndMatchesTheFactorUnderAGrasp) {
  const SpringModel m = sphere_model(3);
  const auto pts = surface_points_near(m, Vec3(0.03, 0, 0), 0.006);
  ASSERT_GT(pts.size(), 2u);
  Path path;
  path.times = {0.0, 0.05};
  path.offsets = {Vec3::Zero(), Vec3(0.006, 0, 0)};  // pull 6 mm outward over 50 ms
  auto run = [&](GlobalStep g) {
    Simulation sim(m, options(SolverKind::Projective, g, 60));
    sim.add(std::make_shared<Grasp>(pts, path, 0.0, 1.0));
    for (int k = 0; k < 80; ++k) sim.step();
    for (int i : pts)  // held exactly where the path says
      EXPECT_LT((sim.state().x.segment<3>(3 * i) -
                 (m.rest_positions.segment<3>(3 * i) + Vec3(0.006, 0, 0)))
                    .norm(),
                1e-9);
    return Eigen::VectorXd(sim.state().x);
  };
  const Eigen::VectorXd direct = run(GlobalStep::Direct);
  const double motion = (direct - m.rest_positions).norm();
  ASSERT_GT(motion, 1e-3);
  EXPECT_LT((run(GlobalStep::Chebyshev) - direct).norm(), 1e-6 * motion);
}

TEST(GlobalStep, AutoTakesChebyshevOnASurfaceAndTheFactorForAStiffInterior) {
  // Seen through the results: auto's bits equal those of the step it chose. Plain spokes 100x
  // the surface's stiffness at 60 Hz leave the sweep contracting too slowly (rho > 0.95): auto
  // keeps the factor there (the Stability tests run auto there too).
  const SpringModel surface = sphere_model(3);
  const Vec3 force(0, 0, -0.2);
  auto on = [&](const SpringModel& m, GlobalStep g) {
    return pushed(m, options(SolverKind::Projective, g, 10), force, 30);
  };
  const Eigen::VectorXd surface_auto = on(surface, GlobalStep::Auto);
  EXPECT_EQ(surface_auto, on(surface, GlobalStep::Chebyshev));
  EXPECT_NE(surface_auto, on(surface, GlobalStep::Direct));
  const SpringModel stiff = test::stiff_interior_model();
  SimulationOptions o = options(SolverKind::Projective, GlobalStep::Auto, 10, 1.0 / 60.0);
  auto at_sixty = [&](GlobalStep g) {
    o.solver.global_step = g;
    return pushed(stiff, o, force, 30);
  };
  const Eigen::VectorXd stiff_auto = at_sixty(GlobalStep::Auto);
  EXPECT_EQ(stiff_auto, at_sixty(GlobalStep::Direct));
  EXPECT_NE(stiff_auto, at_sixty(GlobalStep::Chebyshev));
}

TEST(GlobalStep, ChebyshevOnAStiffInteriorIsPreconditionedByIt) {
  // Spokes 100x stiffer than the surface at 60 Hz: a plain Jacobi sweep contracts by rho 0.998
  // there and would be nowhere near the answer in 40 iterations. With the interior's springs
  // in its preconditioner the sweep converges to the factor's answer.
  const SpringModel stiff = test::stiff_interior_model();
  const Vec3 force(0, 0, -0.2);
  auto at_sixty = [&](GlobalStep g, int iterations) {
    return pushed(stiff, options(SolverKind::Projective, g, iterations, 1.0 / 60.0), force, 20);
  };
  const Eigen::VectorXd exact = at_sixty(GlobalStep::Direct, 400);
  const double motion = (exact - stiff.rest_positions).norm();
  ASSERT_GT(motion, 1e-4);
  double last = 1e300;
  for (int iterations : {10, 20, 40}) {
    const double error = (at_sixty(GlobalStep::Chebyshev, iterations) - exact).norm() / motion;
    EXPECT_LT(error, last) << iterations << " iterations";
    last = error;
  }
  EXPECT_LT(last, 1e-3);
}

TEST(GlobalStep, ChebyshevTurnsClustersWithTheirPoints) {
  // The hybrid's atom and spokes in miniature. The global step's matrix resists turning the cluster
  // with its points, which the model does not (the local step turns the cluster): the factor's
  // steps creep toward such a turn, and the sweep, whose preconditioner takes the turns out, gets
  // there.
  const SpringModel m = stiff_clustered_ball();
  // Sideways on the pole, so the cluster turns.
  const Vec3 force(0.15, 0, 0);
  auto run = [&](GlobalStep g, int iterations) {
    return pushed(m, options(SolverKind::Projective, g, iterations), force, 60);
  };
  const Eigen::VectorXd exact = run(GlobalStep::Direct, 1000);
  const double motion = (exact - m.rest_positions).norm();
  ASSERT_GT(motion, 1e-4);
  const double direct = (run(GlobalStep::Direct, 10) - exact).norm() / motion;
  const Eigen::VectorXd chebyshev10 = run(GlobalStep::Chebyshev, 10);
  const double chebyshev = (chebyshev10 - exact).norm() / motion;
  // Measured: the sweep 9e-8 of the motion, the factor 8.7e-3 (the sweep without the turns
  // taken out: 2.9e-3).
  EXPECT_LT(chebyshev, 1e-6);
  EXPECT_LT(chebyshev, 0.01 * direct);
  // Converging that well, it is auto's choice.
  EXPECT_EQ(run(GlobalStep::Auto, 10), chebyshev10);
}

TEST(GlobalStep, TheEarlyStopEndsEachStepOnceConverged) {
  // The presets' tolerance: a step ends once its update is below that fraction of its motion.
  // On the clustered ball (the hybrid in miniature) the sweep then stops well short of its cap and
  // still ends closer to the converged answer than the factor's 10 fixed iterations.
  const SpringModel m = stiff_clustered_ball();
  const Vec3 force(0.15, 0, -0.1);
  auto run = [&](GlobalStep g, int iterations, double tolerance, long* done = nullptr) {
    SimulationOptions o = options(SolverKind::Projective, g, iterations);
    o.solver.tolerance = tolerance;
    Simulation sim(m, o);
    sim.add(std::make_shared<RegionForce>(surface_points_near(m, Vec3(0, 0, 0.03), 0.01), force, 0,
                                          1, 0.02));
    long its = 0;
    for (int k = 0; k < 60; ++k) its += sim.step().solver.iterations;
    EXPECT_EQ(sim.recovered_steps(), 0);
    if (done) *done = its;
    return Eigen::VectorXd(sim.state().x);
  };
  const Eigen::VectorXd exact = run(GlobalStep::Direct, 1000, 0.0);
  const double motion = (exact - m.rest_positions).norm();
  ASSERT_GT(motion, 1e-4);
  const double direct = (run(GlobalStep::Direct, 10, 0.0) - exact).norm() / motion;
  long its = 0;
  const double early =
      (run(GlobalStep::Chebyshev, 10, kPresetTolerance, &its) - exact).norm() / motion;
  long full = 0;
  run(GlobalStep::Chebyshev, 10, 0.0, &full);
  // Measured: 208 of 600 iterations, 1.4e-4 of the motion from converged against the factor's
  // 2.3e-3; a tenth of the tolerance, 315 iterations and 1.5e-6.
  EXPECT_EQ(full, 600);
  EXPECT_LT(its, 0.6 * full) << "the early stop must save iterations";
  EXPECT_GE(its, 60) << "every step iterates at least once";
  EXPECT_LT(early, direct);
  // A tighter tolerance is closer still, at more iterations.
  long tight_its = 0;
  const double tight =
      (run(GlobalStep::Chebyshev, 10, 0.1 * kPresetTolerance, &tight_its) - exact).norm() / motion;
  EXPECT_LT(tight, early);
  EXPECT_GT(tight_its, its);
}

TEST(GlobalStep, EachStepStartsFromTheMotionCarriedOn) {
  // The first guess x + dt v + dt^2 a, a the last step's change of velocity over dt: under a
  // smooth load it is closer to the step's answer than x + dt v, so the early stop comes
  // sooner; the answer itself does not depend on where the iterations start.
  const SpringModel m = stiff_clustered_ball();
  const auto keep = [](SimState&) {};
  const auto forget = [](SimState& s) { s.acceleration.resize(0); };
  for (GlobalStep g : {GlobalStep::Direct, GlobalStep::Chebyshev}) {
    const Eigen::VectorXd exact = ramped_push(m, g, 300, 0.0, keep);
    const double motion = (exact - m.rest_positions).norm();
    ASSERT_GT(motion, 1e-4);
    EXPECT_LT((ramped_push(m, g, 300, 0.0, forget) - exact).norm(), 1e-9 * motion)
        << global_step_name(g);
    long carried = 0, plain = 0;
    const double with =
        (ramped_push(m, g, 10, kPresetTolerance, keep, &carried) - exact).norm() / motion;
    const double without =
        (ramped_push(m, g, 10, kPresetTolerance, forget, &plain) - exact).norm() / motion;
    // Measured over 120 steps: the factor 511 iterations against 1130, 4.5e-4 of the motion from
    // converged against 1.1e-3; the sweep (which also extrapolates a, below) 258 against 561,
    // 5.9e-7 against 6.6e-6.
    EXPECT_LT(carried, 0.8 * plain) << global_step_name(g);
    EXPECT_LT(with, 1e-3) << global_step_name(g);
    EXPECT_LT(without, 2e-3) << global_step_name(g);
  }
}

TEST(GlobalStep, TheSweepCarriesTheAccelerationsChangeOn) {
  // Under a smoothly growing push the acceleration itself changes smoothly: the sweep's first
  // guess takes 2a - a_earlier for a (SimState::earlier_acceleration), which misses only the
  // change of that change, so its first update is smaller and the early stop comes sooner.
  const SpringModel m = stiff_clustered_ball();
  const GlobalStep g = GlobalStep::Chebyshev;
  const auto keep = [](SimState&) {};
  const auto forget = [](SimState& s) { s.earlier_acceleration.resize(0); };
  const Eigen::VectorXd exact = ramped_push(m, g, 300, 0.0, keep);
  const double motion = (exact - m.rest_positions).norm();
  EXPECT_LT((ramped_push(m, g, 300, 0.0, forget) - exact).norm(), 1e-9 * motion);
  long extrapolated = 0, last = 0;
  const double with =
      (ramped_push(m, g, 10, kPresetTolerance, keep, &extrapolated) - exact).norm() / motion;
  const double without =
      (ramped_push(m, g, 10, kPresetTolerance, forget, &last) - exact).norm() / motion;
  // Measured over 120 steps: 258 iterations against 380, 5.9e-7 of the motion from converged
  // against 6.2e-5.
  EXPECT_LT(extrapolated, 0.9 * last);
  EXPECT_LT(with, 1e-3);
  EXPECT_LT(without, 1e-3);
}

TEST(GlobalStep, TheFirstGuessCarriesOnOnlyMotionTheStepResolves) {
  // A step long against the springs' periods, under a push switched on at once: implicit Euler
  // changes the velocity by all of it each step, and carrying that change on would overshoot
  // into a state ten iterations cannot bring back (the stress sweep's cell: the guard had to
  // split these steps). The guess then leaves the acceleration out.
  SpringModel m = build_surface_model(make_icosphere(2, 30.0));
  for (Spring& s : m.springs) s.stiffness = 1e3;
  for (GlobalStep g : {GlobalStep::Direct, GlobalStep::Chebyshev})
    for (double dt : {1.0 / 60, 1.0 / 30}) {
      Simulation sim(m, options(SolverKind::Projective, g, 10, dt));
      sim.add(std::make_shared<RegionForce>(surface_points_near(m, Vec3(0, 0, 0.03), 0.012),
                                            Vec3(0, 0, -100), 0.0, 1e9, 0.02));
      for (int k = 0; k < 30; ++k) sim.step();
      EXPECT_TRUE(sim.state().x.allFinite());
      EXPECT_EQ(sim.recovered_steps(), 0) << global_step_name(g) << ", dt " << dt;
    }
}

TEST(GlobalStep, ASettledOrganCostsAnIterationAStep) {
  // Under a held push the surface comes to rest. The early stop's motion scale never drops
  // below 1e-5 of the organ's size, so a settled step ends after one iteration instead of
  // spending all of them on motions of nanometres.
  const SpringModel m = sphere_model(2);
  SimulationOptions o = options(SolverKind::Projective, GlobalStep::Chebyshev, 10);
  o.solver.tolerance = kPresetTolerance;
  Simulation sim(m, o);
  sim.add(std::make_shared<RegionForce>(surface_points_near(m, Vec3(0, 0, 0.03), 0.01),
                                        Vec3(0, 0, -0.3), 0, 1e9, 0.02));
  long first = 0, last = 0;
  for (int k = 0; k < 4000; ++k) {
    const int its = sim.step().solver.iterations;
    if (k < 200) first += its;
    if (k >= 3800) last += its;
  }
  // Measured: 898 iterations in the first 200 steps, 200 in the last 200.
  EXPECT_GT(first, 400) << "a moving surface iterates";
  EXPECT_LE(last, 300);
}

namespace {

// The sphere with a volume term (bulk modulus 20 kPa by default).
SpringModel filled_sphere(int level, double modulus = 2e4) {
  SpringModel m = sphere_model(level);
  set_volume_modulus(m, modulus);
  return m;
}

double volume_change(const SpringModel& m, const Eigen::VectorXd& x) {
  return enclosed_volume(m, x) / enclosed_volume(m, m.rest_positions) - 1;
}

}  // namespace

TEST(GlobalStep, TheVolumeTermKeepsTheVolumeInEverySolver) {
  // A hard push on the pole dents the sphere: without the term it loses volume, with it the
  // rest of the surface bulges out instead. The projective solver takes the term linearised
  // over each step, exactly: its two global steps converge to one answer, and that answer is
  // within a step's linearisation of implicit Euler's.
  const SpringModel plain = sphere_model(2);
  const SpringModel filled = filled_sphere(2);
  const Vec3 force(0, 0, -0.6);
  const Eigen::VectorXd plain_x =
      pushed(plain, options(SolverKind::Projective, GlobalStep::Direct, 100), force, 150);
  const Eigen::VectorXd implicit =
      pushed(filled, options(SolverKind::ImplicitEuler, GlobalStep::Auto, 30), force, 150);
  const Eigen::VectorXd direct =
      pushed(filled, options(SolverKind::Projective, GlobalStep::Direct, 400), force, 150);
  const Eigen::VectorXd chebyshev =
      pushed(filled, options(SolverKind::Projective, GlobalStep::Chebyshev, 400), force, 150);
  // Measured: 6.6% lost without the term, 0.58% with it in each solver; the global steps
  // 1.3e-8 of the motion apart, the projective solver 1.8e-3 from implicit Euler.
  const double lost = -volume_change(plain, plain_x);
  ASSERT_GT(lost, 0.03) << "the push must dent the plain sphere";
  for (const Eigen::VectorXd* x : {&implicit, &direct, &chebyshev})
    EXPECT_LT(std::abs(volume_change(filled, *x)), 0.15 * lost);
  const double motion = (implicit - filled.rest_positions).norm();
  EXPECT_LT((chebyshev - direct).norm() / motion, 1e-7);
  EXPECT_LT((direct - implicit).norm() / motion, 1e-2);
}

TEST(GlobalStep, TheVolumeTermDoesNotSlowTheSweep) {
  // The term's rank-one part is in the sweep's preconditioner (Sherman-Morrison), so the sweep
  // converges as fast as without it (a dent without buckling, as in the first test).
  const Vec3 force(0, 0, -0.08);
  auto error = [&](const SpringModel& m, int iterations) {
    const Eigen::VectorXd exact =
        pushed(m, options(SolverKind::Projective, GlobalStep::Direct, 400), force, 150);
    return (pushed(m, options(SolverKind::Projective, GlobalStep::Chebyshev, iterations), force,
                   150) -
            exact)
               .norm() /
           (exact - m.rest_positions).norm();
  };
  const SpringModel plain = sphere_model(2), filled = filled_sphere(2);
  // Measured at 5 iterations: 4.66e-5 without the term, 4.59e-5 with it.
  const double with = error(filled, 5), without = error(plain, 5);
  EXPECT_LT(with, 2 * without);
  EXPECT_LT(with, 1e-4);
}

TEST(GlobalStep, TheVolumeTermHoldsUnderAGraspInTheSweep) {
  // Grasped points moved inward change the volume by themselves: their part of u . (z - x)
  // must count, or the two global steps part ways.
  const SpringModel plain = sphere_model(2), filled = filled_sphere(2);
  const auto pts = surface_points_near(plain, Vec3(0.03, 0, 0), 0.012);
  ASSERT_GT(pts.size(), 2u);
  Path path;
  path.times = {0.0, 0.05};
  path.offsets = {Vec3::Zero(), Vec3(-0.008, 0, 0)};
  auto run = [&](const SpringModel& m, GlobalStep g) {
    Simulation sim(m, options(SolverKind::Projective, g, 300));
    sim.add(std::make_shared<Grasp>(pts, path, 0.0, 1.0));
    for (int k = 0; k < 80; ++k) sim.step();
    return sim.state().x;
  };
  const Eigen::VectorXd direct = run(filled, GlobalStep::Direct),
                        chebyshev = run(filled, GlobalStep::Chebyshev);
  EXPECT_LT((chebyshev - direct).norm() / (direct - filled.rest_positions).norm(), 1e-8);
  const double lost = -volume_change(plain, run(plain, GlobalStep::Direct));
  ASSERT_GT(lost, 0.005);
  EXPECT_LT(std::abs(volume_change(filled, direct)), 0.5 * lost);
}

TEST(GlobalStep, TheVolumeTermShortensTheExplicitStep) {
  // Its rank-one stiffness adds a fast mode: the stable step bound must see it, and symplectic
  // Euler must stay stable at 90% of the bound.
  const SpringModel plain = sphere_model(2);
  const SpringModel stiff = filled_sphere(2, 2e6);
  const double bound = stable_step_bound(stiff);
  EXPECT_LT(bound, 0.8 * stable_step_bound(plain));
  const SimulationOptions o =
      options(SolverKind::SymplecticEuler, GlobalStep::Auto, 1, 0.9 * bound);
  const Eigen::VectorXd x = pushed(stiff, o, Vec3(0, 0, -0.05), 400);
  ASSERT_TRUE(x.allFinite());
  EXPECT_LT((x - stiff.rest_positions).cwiseAbs().maxCoeff(), 0.03);
}

TEST(GlobalStep, TheThreadCountDoesNotChangeTheBits) {
  // 40962 points: enough that the residual's spring and point loops split across threads
  // (from 20000 points).
  const SpringModel m = sphere_model(6);
  auto run = [&](int threads) {
    SimulationOptions o = options(SolverKind::Projective, GlobalStep::Chebyshev, 10);
    o.solver.threads = threads;
    return pushed(m, o, Vec3(0, 0, -0.4), 3);
  };
  const Eigen::VectorXd one = run(1);
  EXPECT_GT((one - m.rest_positions).norm(), 0);
  EXPECT_EQ(one, run(2));
}

TEST(GlobalStep, NamesParseAndUnknownOnesAreRefused) {
  EXPECT_EQ(parse_global_step("auto"), GlobalStep::Auto);
  EXPECT_EQ(parse_global_step("direct"), GlobalStep::Direct);
  EXPECT_EQ(parse_global_step("cholesky"), GlobalStep::Direct);
  EXPECT_EQ(parse_global_step("chebyshev"), GlobalStep::Chebyshev);
  EXPECT_EQ(parse_global_step("jacobi"), GlobalStep::Chebyshev);
  for (GlobalStep g : {GlobalStep::Auto, GlobalStep::Direct, GlobalStep::Chebyshev})
    EXPECT_EQ(parse_global_step(global_step_name(g)), g);
  try {
    parse_global_step("multigrid", "--global-step");
    FAIL() << "accepted an unknown global step";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--global-step multigrid"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("chebyshev"), std::string::npos);
  }
}
