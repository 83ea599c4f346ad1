// Solvers against analytic solutions: a single spring's period and damping decay (with each
// solver's order of error), a hanging chain's static stretch, and symplectic Euler's
// long-run energy behaviour.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "medspring/mesh/icosphere.hpp"
#include "medspring/model/spring_forces.hpp"
#include "medspring/model/surface_model.hpp"
#include "medspring/solve/solver.hpp"

using namespace medspring;

namespace {

// Point 0 held at the origin, point 1 of mass m on a spring of rest length L along x.
SpringModel two_point_spring(double m, double k, double L, double c_point = 0) {
  SpringModel model;
  model.rest_positions = Eigen::VectorXd::Zero(6);
  model.rest_positions[3] = L;
  model.mass = Eigen::Vector2d(1.0, m);
  model.point_damping = Eigen::Vector2d(0.0, c_point);
  Spring s;
  s.points = {0, 1, -1};
  s.weights = {1.0, -1.0, 0.0};
  s.count = 2;
  s.rest = L;
  s.stiffness = k;
  model.springs.push_back(s);
  return model;
}

StepLoads hold_first() {
  StepLoads l;
  l.fixed = {0};
  l.targets = {Vec3::Zero()};
  return l;
}

// Times of upward zero crossings of x1 - L, interpolated linearly.
std::vector<double> crossings(const SpringModel& model, SolverOptions o, double dt,
                              double amplitude, double duration) {
  auto solver = make_solver(model, o);
  SimState s = rest_state(model);
  s.x[3] += amplitude;
  const double L = model.springs[0].rest;
  std::vector<double> out;
  double prev = amplitude;
  const StepLoads loads = hold_first();
  while (s.time < duration) {
    solver->step(s, loads, dt);
    const double cur = s.x[3] - L;
    if (prev < 0 && cur >= 0) out.push_back(s.time - dt * cur / (cur - prev));
    prev = cur;
  }
  return out;
}

double measured_period(const SpringModel& m, SolverOptions o, double dt, double duration) {
  const auto c = crossings(m, o, dt, 1e-4, duration);
  return (c.back() - c.front()) / (c.size() - 1);
}

SolverOptions with(SolverKind kind, int iterations = 10) {
  SolverOptions o;
  o.kind = kind;
  o.iterations = iterations;
  return o;
}

const double kMass = 0.01, kStiff = 40.0;
const double kOmega = std::sqrt(kStiff / kMass);  // 63.2 rad/s
const double kPeriod = 2 * M_PI / kOmega;

}  // namespace

TEST(SingleSpring, SymplecticEulerPeriodIsSecondOrderAccurate) {
  const SpringModel m = two_point_spring(kMass, kStiff, 0.01);
  const double dt = 1e-3;
  const double e1 =
      std::abs(measured_period(m, with(SolverKind::SymplecticEuler), dt, 20 * kPeriod) - kPeriod);
  const double e2 = std::abs(
      measured_period(m, with(SolverKind::SymplecticEuler), dt / 2, 20 * kPeriod) - kPeriod);
  // Discrete frequency 2/dt asin(omega dt / 2): period error omega^2 dt^2 / 24.
  const double predicted = kPeriod * kOmega * kOmega * dt * dt / 24;
  EXPECT_NEAR(e1, predicted, 0.15 * predicted);
  EXPECT_NEAR(e1 / e2, 4.0, 0.6);
}

TEST(SingleSpring, ImplicitEulerDampsAtItsAnalyticRateWithFirstOrderError) {
  // Backward Euler on an undamped oscillator multiplies the amplitude by 1/sqrt(1 + w^2 dt^2)
  // per step: an error in energy of first order in dt.
  const SpringModel m = two_point_spring(kMass, kStiff, 0.01);
  auto amplitude_after = [&](SolverKind kind, int iterations, double dt, int steps) {
    auto solver = make_solver(m, with(kind, iterations));
    SimState s = rest_state(m);
    s.x[3] += 1e-4;
    const StepLoads loads = hold_first();
    for (int k = 0; k < steps; ++k) solver->step(s, loads, dt);
    const double u = s.x[3] - 0.01, v = s.v[3];
    return std::sqrt(u * u + v * v / (kOmega * kOmega));  // amplitude from the phase-space radius
  };
  const double dt = 1e-3;
  const int steps = static_cast<int>(5 * kPeriod / dt);
  const double predicted = 1e-4 * std::pow(1 + kOmega * kOmega * dt * dt, -0.5 * steps);
  // A stretched spring of non-zero rest length is linear along its axis: the discrete map's
  // amplitude matches the formula up to the discrete phase-space radius's wobble.
  EXPECT_NEAR(amplitude_after(SolverKind::ImplicitEuler, 10, dt, steps), predicted, 0.02 * 1e-4);
  EXPECT_NEAR(amplitude_after(SolverKind::Projective, 50, dt, steps), predicted, 0.02 * 1e-4);
  // First order: the log-amplitude lost over the same time halves with the step.
  const double loss1 = -std::log(amplitude_after(SolverKind::ImplicitEuler, 10, dt, steps) / 1e-4);
  const double loss2 =
      -std::log(amplitude_after(SolverKind::ImplicitEuler, 10, dt / 2, 2 * steps) / 1e-4);
  EXPECT_NEAR(loss1 / loss2, 2.0, 0.05);
}

TEST(SingleSpring, EverySolverFindsThePeriodAtSmallSteps) {
  const SpringModel m = two_point_spring(kMass, kStiff, 0.01);
  for (SolverKind kind :
       {SolverKind::SymplecticEuler, SolverKind::ImplicitEuler, SolverKind::Projective}) {
    const double T = measured_period(m, with(kind, 20), 1e-4, 10 * kPeriod);
    EXPECT_NEAR(T, kPeriod, 2e-3 * kPeriod) << solver_name(kind);
  }
}

TEST(SingleSpring, PointDamperDecaysAtRateCOverTwoM) {
  const double c = 0.05;  // N s/m: decay rate c/2m = 2.5 /s, lightly damped
  const SpringModel m = two_point_spring(kMass, kStiff, 0.01, c);
  for (SolverKind kind :
       {SolverKind::SymplecticEuler, SolverKind::ImplicitEuler, SolverKind::Projective}) {
    auto solver = make_solver(m, with(kind, 20));
    SimState s = rest_state(m);
    s.x[3] += 1e-4;
    const StepLoads loads = hold_first();
    const double dt = 1e-5;
    auto radius = [&] {
      const double u = s.x[3] - 0.01, v = s.v[3];
      return std::sqrt(u * u + v * v / (kOmega * kOmega));
    };
    while (s.time < 0.2) solver->step(s, loads, dt);
    const double a1 = radius(), t1 = s.time;
    while (s.time < 1.0) solver->step(s, loads, dt);
    const double rate = std::log(a1 / radius()) / (s.time - t1);
    // Backward Euler adds omega^2 dt / 2 of numerical damping (0.02 /s here).
    const double numerical = kind == SolverKind::SymplecticEuler ? 0.0 : 0.5 * kOmega * kOmega * dt;
    EXPECT_NEAR(rate, c / (2 * kMass) + numerical, 0.02 * c / (2 * kMass)) << solver_name(kind);
  }
}

TEST(HangingChain, EachSpringStretchesByTheWeightBelowOverItsStiffness) {
  // Five masses below a held point, 1 cm springs, gravity along -z.
  const int N = 5;
  const double m = 0.002, k = 20.0, L = 0.01, g = 9.81;
  SpringModel model;
  model.rest_positions = Eigen::VectorXd::Zero(3 * (N + 1));
  for (int i = 0; i <= N; ++i) model.rest_positions[3 * i + 2] = -L * i;
  model.mass = Eigen::VectorXd::Constant(N + 1, m);
  model.point_damping = Eigen::VectorXd::Constant(N + 1, 0.02);
  for (int i = 0; i < N; ++i) {
    Spring s;
    s.points = {i, i + 1, -1};
    s.weights = {1, -1, 0};
    s.count = 2;
    s.rest = L;
    s.stiffness = k;
    s.damping = 0.01;
    model.springs.push_back(s);
  }
  for (SolverKind kind :
       {SolverKind::SymplecticEuler, SolverKind::ImplicitEuler, SolverKind::Projective}) {
    auto solver = make_solver(model, with(kind, 20));
    SimState s = rest_state(model);
    StepLoads loads;
    loads.fixed = {0};
    loads.targets = {Vec3::Zero()};
    loads.force = Eigen::VectorXd::Zero(3 * (N + 1));
    for (int i = 0; i <= N; ++i) loads.force[3 * i + 2] = -m * g;
    for (int step = 0; step < 20000; ++step) solver->step(s, loads, 5e-4);
    for (int i = 0; i < N; ++i) {
      const double stretch = (s.x.segment<3>(3 * i) - s.x.segment<3>(3 * (i + 1))).norm() - L;
      const double expected = (N - i) * m * g / k;
      EXPECT_NEAR(stretch, expected, 1e-3 * expected) << solver_name(kind) << " spring " << i;
    }
  }
}

TEST(EnergyDrift, UndampedSymplecticEulerStaysBoundedOver1e5Steps) {
  SurfaceModelOptions o;
  o.structural = {40.0, 0.0};
  o.angular = {20.0, 0.0};
  o.return_springs = {4.0, 0.0};
  o.point_damping_per_s = 0.0;
  const SpringModel m = build_surface_model(make_icosphere(1, 25.0), o);
  auto solver = make_solver(m, with(SolverKind::SymplecticEuler));
  SimState s = rest_state(m);
  std::mt19937 rng(12);
  std::normal_distribution<double> n(0, 0.02);
  for (int i = 0; i < s.v.size(); ++i) s.v[i] = n(rng);
  const double dt = 0.05 * stable_step_bound(m);
  const StepLoads none;
  auto energy = [&] {
    // Symplectic Euler conserves a shadow energy; evaluate at the half-step velocity proxy.
    return kinetic_energy(m, s.v) + elastic_energy(m, s.x);
  };
  const double e0 = energy();
  double early = 0, late = 0, lo = e0, hi = e0;
  const int steps = 100000, window = 2000;
  for (int k = 0; k < steps; ++k) {
    solver->step(s, none, dt);
    const double e = energy();
    lo = std::min(lo, e);
    hi = std::max(hi, e);
    if (k < window) early += e / window;
    if (k >= steps - window) late += e / window;
  }
  EXPECT_LT((hi - lo) / e0, 0.10);               // bounded oscillation (of order omega dt)
  EXPECT_LT(std::abs(late - early) / e0, 0.01);  // and no secular drift
}
