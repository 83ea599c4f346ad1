// Dampers along their springs in the projective solver (DamperMode::AlongSpringEverywhere, the
// paper's equation 1): the residual's spring part against the springs' forces with each damper
// frozen along its spring's direction at the step's start; a single damped spring against the
// analytic damped oscillator; a spinning spring, whose along-spring damper leaves its angular
// momentum alone where an isotropic one takes it; and whole steps against implicit Euler, which
// freezes its dampers the same way.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "medspring/mesh/icosphere.hpp"
#include "medspring/model/spring_forces.hpp"
#include "medspring/model/surface_model.hpp"
#include "medspring/solve/solver.hpp"
#include "medspring/solve/spring_kernels.hpp"
#include "model/clustered_ball.hpp"

using namespace medspring;

namespace {

std::vector<double> four_per_point(const Eigen::VectorXd& v) {
  std::vector<double> out(4 * (v.size() / 3), 0.0);
  for (Eigen::Index i = 0; i < v.size() / 3; ++i)
    for (int c = 0; c < 3; ++c) out[4 * i + c] = v[3 * i + c];
  return out;
}

// The residual's spring part at z for a step that started at x (3 per point).
Eigen::VectorXd kernel_residual(const SpringModel& m, const Eigen::VectorXd& x,
                                const Eigen::VectorXd& z, double dt) {
  SpringKernels kernels(m, true);
  const std::vector<double> x4 = four_per_point(x), z4 = four_per_point(z);
  std::vector<double> constant4(x4.size(), 0.0), out4(x4.size(), 1.0);
  kernels.begin_residual_step(x4.data(), 1.0 / dt, constant4.data());  // and the directions
  kernels.residual(z4.data(), out4.data(), false);
  Eigen::VectorXd out(x.size());
  for (Eigen::Index i = 0; i < x.size() / 3; ++i)
    for (int c = 0; c < 3; ++c) out[3 * i + c] = out4[4 * i + c] + constant4[4 * i + c];
  return out;
}

// The same, the plain way: each kept spring's elastic force at z, and its damper
// -(c/dt) n0 n0^T (d(z) - d(x)) with n0 its direction at x.
Eigen::VectorXd reference_residual(const SpringModel& m, const Eigen::VectorXd& x,
                                   const Eigen::VectorXd& z, double dt) {
  SpringModel kept = m;
  kept.springs.clear();
  for (const Spring& s : m.springs)
    if (!folded_anchor(s, m.damper_mode)) kept.springs.push_back(s);
  SpringKernels plain(kept, false);
  Eigen::VectorXd f = Eigen::VectorXd::Zero(x.size());
  plain.add_forces(z.data(), nullptr, m.damper_mode, f.data());
  for (const Spring& s : kept.springs) {
    const Vec3 n0 = s.vector(x).normalized();
    const Vec3 damper = -(s.damping / dt) * n0 * n0.dot(s.vector(z) - s.vector(x));
    for (int k = 0; k < s.count; ++k) f.segment<3>(3 * s.points[k]) += s.weights[k] * damper;
  }
  return f;
}

// Point 0 held at the origin, point 1 of mass m on a spring of rest length L along `axis`,
// with a damper c along it: the damped oscillator m r'' + c r' + k (r - L) = 0.
SpringModel damped_spring(double m, double k, double c, double L, const Vec3& axis) {
  SpringModel model;
  model.rest_positions = Eigen::VectorXd::Zero(6);
  model.rest_positions.segment<3>(3) = L * axis;
  model.mass = Eigen::Vector2d(1.0, m);
  model.point_damping = Eigen::Vector2d::Zero();
  model.springs.push_back(make_spring({{0, 1.0}, {1, -1.0}}, Vec3::Zero(), SpringFamily::Structural,
                                      {k, c}, model.rest_positions));
  model.damper_mode = DamperMode::AlongSpringEverywhere;
  return model;
}

StepLoads hold_first() {
  StepLoads l;
  l.fixed = {0};
  l.targets = {Vec3::Zero()};
  return l;
}

SolverOptions projective(GlobalStep global, int iterations = 10) {
  SolverOptions o;
  o.kind = SolverKind::Projective;
  o.global_step = global;
  o.iterations = iterations;
  return o;
}

// Two equal masses at +-L/2 along x on a spring of rest length L with a damper c, spinning
// about z at `omega` (no point dampers, no loads): angular momentum about the centre.
SpringModel dumbbell(double c, DamperMode mode) {
  SpringModel model;
  model.rest_positions = Eigen::VectorXd::Zero(6);
  model.rest_positions[0] = -0.01;
  model.rest_positions[3] = 0.01;
  model.mass = Eigen::Vector2d(0.01, 0.01);
  model.point_damping = Eigen::Vector2d::Zero();
  model.springs.push_back(make_spring({{0, 1.0}, {1, -1.0}}, Vec3::Zero(), SpringFamily::Structural,
                                      {40.0, c}, model.rest_positions));
  model.damper_mode = mode;
  return model;
}

double angular_momentum_z(const SpringModel& m, const SimState& s) {
  double l = 0;
  for (int i = 0; i < m.num_points(); ++i)
    l += m.mass[i] * Vec3(s.x.segment<3>(3 * i)).cross(Vec3(s.v.segment<3>(3 * i))).z();
  return l;
}

double spun_momentum_kept(DamperMode mode, const SolverOptions& o) {
  const SpringModel m = dumbbell(0.02, mode);
  SimState s = rest_state(m);
  const double omega = 2.0;  // rad/s: the spring stretches by m omega^2 r / k, 1e-6 of it
  s.v[1] = -omega * 0.01;
  s.v[4] = omega * 0.01;
  const double l0 = angular_momentum_z(m, s);
  auto solver = make_solver(m, o);
  for (int step = 0; step < 1000; ++step) solver->step(s, StepLoads{}, 1e-3);
  return angular_momentum_z(m, s) / l0;
}

}  // namespace

TEST(AlongSpringDampers, TheResidualIsTheForceWithEachDamperAlongItsSpringAtTheStart) {
  // The clustered ball (surface, return and clustered springs, jittered), with dampers on some
  // return springs (which then stay in the kernels, to act along themselves) and one spring
  // with an offset.
  Eigen::VectorXd x;
  SpringModel m = test::clustered_ball(3, x, 2e-3, 2);
  m.springs.push_back(make_spring({{0, 1.0}, {1, -1.0}}, Vec3(2e-3, -1e-3, 4e-3),
                                  SpringFamily::Structural, {50.0, 0.05}, m.rest_positions));
  int damped_returns = 0;
  for (Spring& s : m.springs)
    if (s.family == SpringFamily::Return && s.points[0] % 3 == 0) {
      s.damping = 0.03;
      ++damped_returns;
    }
  ASSERT_GT(damped_returns, 0);
  m.damper_mode = DamperMode::AlongSpringEverywhere;
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0, 5e-4);
  Eigen::VectorXd z = x;
  for (Eigen::Index i = 0; i < z.size(); ++i) z[i] += n(rng);
  for (double dt : {1e-3, 1.0 / 60.0}) {
    SCOPED_TRACE(dt);
    const Eigen::VectorXd r = kernel_residual(m, x, z, dt), f = reference_residual(m, x, z, dt);
    EXPECT_GT(f.norm(), 0);
    EXPECT_LT((r - f).norm(), 1e-11 * f.norm());
  }
}

TEST(AlongSpringDampers, ASingleDampedSpringDecaysAsTheAnalyticOscillator) {
  // x(t) = A e^(-g t) (cos w t + g/w sin w t), g = c / 2m, w = sqrt(k/m - g^2). Backward Euler's
  // own damping at this step is k dt / 2c = 0.3% of the damper's.
  const double m = 0.01, k = 40, c = 0.0632, L = 0.01, A = 1e-3, dt = 1e-5;
  const Vec3 axis = Vec3(1, 2, 2) / 3;  // not along a coordinate axis
  const double g = c / (2 * m), w = std::sqrt(k / m - g * g);
  for (GlobalStep global : {GlobalStep::Direct, GlobalStep::Chebyshev}) {
    SCOPED_TRACE(global_step_name(global));
    const SpringModel model = damped_spring(m, k, c, L, axis);
    auto solver = make_solver(model, projective(global));
    SimState s = rest_state(model);
    s.x.segment<3>(3) += A * axis;
    double worst = 0;
    while (s.time < 0.5) {  // five periods: the amplitude falls to a fifth
      solver->step(s, hold_first(), dt);
      const double t = s.time, r = Vec3(s.x.segment<3>(3)).norm() - L;
      const double exact = A * std::exp(-g * t) * (std::cos(w * t) + g / w * std::sin(w * t));
      worst = std::max(worst, std::abs(r - exact));
      // It stays on its axis: no damper or spring pushes it across.
      EXPECT_LT((Vec3(s.x.segment<3>(3)) - (L + r) * axis).norm(), 1e-12);
    }
    EXPECT_LT(worst, 0.01 * A);
  }
}

TEST(AlongSpringDampers, ASpinningSpringKeepsItsAngularMomentum) {
  // Along-spring dampers are central forces: they take no angular momentum (backward Euler's
  // own damping of the turn, dt^2 omega^2 a step, takes 0.4% over the second). The projective
  // solver's isotropic dampers (DamperMode::AlongSpring) damp the relative velocity, the turn
  // with it: at c / mu = 4 per second almost all of it.
  for (GlobalStep global : {GlobalStep::Direct, GlobalStep::Chebyshev}) {
    SCOPED_TRACE(global_step_name(global));
    EXPECT_GT(spun_momentum_kept(DamperMode::AlongSpringEverywhere, projective(global)), 0.99);
    EXPECT_LT(spun_momentum_kept(DamperMode::AlongSpring, projective(global)), 0.05);
  }
  SolverOptions implicit;
  implicit.kind = SolverKind::ImplicitEuler;
  EXPECT_GT(spun_momentum_kept(DamperMode::AlongSpring, implicit), 0.99);
}

TEST(AlongSpringDampers, ProjectiveStepsConvergeToImplicitEulers) {
  // Both minimise backward Euler's potential with each damper frozen along its spring at the
  // step's start; converged, they take the same steps. A pushed, damped surface (structural,
  // angular and damped return springs) at dt = 1 ms.
  SurfaceModelOptions so;
  so.damper_mode = DamperMode::AlongSpringEverywhere;
  so.structural.damping = 0.2;  // strong, so the dampers' direction matters
  so.return_springs.damping = 0.05;
  const SpringModel m = build_surface_model(make_icosphere(2, 30.0), so);
  StepLoads push;
  push.force = Eigen::VectorXd::Zero(3 * m.num_points());
  for (int i = 0; i < m.num_points(); ++i)
    if (m.rest_positions[3 * i + 2] > 0.02) push.force[3 * i + 2] = -0.05;
  SolverOptions implicit;
  implicit.kind = SolverKind::ImplicitEuler;
  implicit.iterations = 50;
  implicit.newton_tolerance = 1e-12;
  implicit.cg_tolerance = 1e-12;
  implicit.cg_iterations = 2000;
  auto reference = make_solver(m, implicit);
  SimState ref = rest_state(m);
  for (int step = 0; step < 50; ++step) reference->step(ref, push, 1e-3);
  const double moved = (ref.x - m.rest_positions).norm();
  ASSERT_GT(moved, 1e-4);
  for (GlobalStep global : {GlobalStep::Direct, GlobalStep::Chebyshev}) {
    SCOPED_TRACE(global_step_name(global));
    auto solver = make_solver(m, projective(global, 300));
    SimState s = rest_state(m);
    for (int step = 0; step < 50; ++step) solver->step(s, push, 1e-3);
    EXPECT_LT((s.x - ref.x).norm(), 1e-6 * moved);
    // The isotropic dampers of DamperMode::AlongSpring take a visibly different path.
    SpringModel iso = m;
    iso.damper_mode = DamperMode::AlongSpring;
    auto other = make_solver(iso, projective(global, 300));
    SimState o = rest_state(iso);
    for (int step = 0; step < 50; ++step) other->step(o, push, 1e-3);
    EXPECT_GT((o.x - ref.x).norm(), 1e-3 * moved);
  }
}
