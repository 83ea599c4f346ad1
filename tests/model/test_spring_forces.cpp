// Energy, forces and stiffness of every spring family against finite differences.
#include <gtest/gtest.h>

#include <random>

#include "medspring/core/error.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/model/spring_forces.hpp"
#include "medspring/model/surface_model.hpp"
#include "model/finite_differences.hpp"

using namespace medspring;

namespace {

SpringModel perturbed_sphere_model(std::uint32_t seed, Eigen::VectorXd& x) {
  SurfaceModelOptions o;
  o.structural = {35.0, 0.03};
  o.angular = {12.0, 0.02};
  o.return_springs = {3.0, 0.01};
  SpringModel m = build_surface_model(make_icosphere(1, 30.0), o);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, 2e-3);  // 2 mm jitter: stretched and compressed springs
  x = m.rest_positions;
  for (int i = 0; i < x.size(); ++i) x[i] += n(rng);
  return m;
}

}  // namespace

TEST(SpringKernels, GradientAndHessianMatchFiniteDifferences) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 50; ++trial) {
    const Vec3 d(u(rng), u(rng), u(rng));
    const double rest = trial % 5 == 0 ? 0.0 : 0.5 + 0.5 * std::abs(u(rng));  // some zero-length
    const double k = 7.5;
    const double h = 1e-6;
    const Vec3 g = spring_gradient(d, rest, k);
    const Mat3 H = spring_hessian(d, rest, k, false);
    for (int a = 0; a < 3; ++a) {
      Vec3 dp = d, dm = d;
      dp[a] += h;
      dm[a] -= h;
      EXPECT_NEAR(g[a], (spring_energy(dp, rest, k) - spring_energy(dm, rest, k)) / (2 * h), 1e-6);
      const Vec3 col = (spring_gradient(dp, rest, k) - spring_gradient(dm, rest, k)) / (2 * h);
      for (int b = 0; b < 3; ++b) EXPECT_NEAR(H(b, a), col[b], 1e-5);
    }
    // The projected Hessian is positive semi-definite and equal where the spring is stretched.
    const Mat3 P = spring_hessian(d, rest, k, true);
    EXPECT_GE(Eigen::SelfAdjointEigenSolver<Mat3>(P).eigenvalues().minCoeff(), -1e-12);
    if (d.norm() >= rest) {
      EXPECT_LT((P - H).norm(), 1e-12);
    }
  }
}

TEST(AssembledForces, ForcesAreMinusTheEnergyGradient) {
  Eigen::VectorXd x;
  const SpringModel m = perturbed_sphere_model(2, x);
  test::expect_forces_are_minus_the_energy_gradient(m, x, 7);
}

TEST(AssembledForces, StiffnessIsTheForceJacobian) {
  Eigen::VectorXd x;
  const SpringModel m = perturbed_sphere_model(3, x);
  const Eigen::SparseMatrix<double> K = stiffness_matrix(m, x, false);
  EXPECT_LT((Eigen::MatrixXd(K) - Eigen::MatrixXd(K).transpose()).norm(), 1e-9);
  const double h = 1e-7;
  for (int j = 0; j < x.size(); j += 5) {
    Eigen::VectorXd xp = x, xm = x, fp = Eigen::VectorXd::Zero(x.size()), fm = fp;
    xp[j] += h;
    xm[j] -= h;
    add_elastic_forces(m, xp, fp);
    add_elastic_forces(m, xm, fm);
    const Eigen::VectorXd col = -(fp - fm) / (2 * h);
    EXPECT_LT((Eigen::VectorXd(K.col(j)) - col).norm(), 1e-4 * std::max(1.0, col.norm())) << j;
  }
}

TEST(AssembledForces, ProjectedStiffnessIsPositiveSemiDefinite) {
  Eigen::VectorXd x;
  const SpringModel m = perturbed_sphere_model(4, x);
  const Eigen::MatrixXd K(stiffness_matrix(m, x, true));
  EXPECT_GE(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(K).eigenvalues().minCoeff(), -1e-9);
}

TEST(AssembledForces, DampingForcesAreMinusTheDampingMatrixTimesVelocity) {
  Eigen::VectorXd x;
  SpringModel m = perturbed_sphere_model(5, x);
  std::mt19937 rng(6);
  std::normal_distribution<double> n(0, 0.1);
  Eigen::VectorXd v(x.size());
  for (int i = 0; i < v.size(); ++i) v[i] = n(rng);
  for (DamperMode mode : {DamperMode::AlongSpring, DamperMode::Isotropic}) {
    m.damper_mode = mode;
    Eigen::VectorXd f = Eigen::VectorXd::Zero(x.size());
    add_damping_forces(m, x, v, f);
    const Eigen::VectorXd Dv = damping_matrix(m, x) * v;
    EXPECT_LT((f + Dv).norm(), 1e-10 * std::max(1.0, f.norm()));
    EXPECT_LT(f.dot(v), 0);  // dampers only take energy out
  }
}

TEST(AssembledForces, RestStateIsInEquilibrium) {
  const SpringModel m = build_surface_model(make_icosphere(2, 30.0));
  Eigen::VectorXd f = Eigen::VectorXd::Zero(m.rest_positions.size());
  add_elastic_forces(m, m.rest_positions, f);
  EXPECT_LT(f.cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(elastic_energy(m, m.rest_positions), 0.0, 1e-15);
}

TEST(ModelValidation, BadParametersAreNamed) {
  const SpringModel good = build_surface_model(make_icosphere(1, 30.0));
  EXPECT_EQ(validate_model(good), "");
  auto expect_problem = [&](SpringModel m, const std::string& fragment) {
    const std::string p = validate_model(m);
    EXPECT_NE(p.find(fragment), std::string::npos) << p;
    EXPECT_THROW(require_valid_model(m, "model.json"), InputError);
  };
  SpringModel m = good;
  m.springs[3].stiffness = -1;
  expect_problem(m, "stiffness");
  m = good;
  m.springs[5].stiffness = std::nan("");
  expect_problem(m, "stiffness");
  m = good;
  m.mass[2] = 0;
  expect_problem(m, "mass");
  m = good;
  m.springs[0].points[1] = 10000;
  expect_problem(m, "refers to point");
  m = good;
  m.springs[1].damping = -0.5;
  expect_problem(m, "damping");
}
