// The projective step's matrix-free residual (SpringKernels::residual, 4 lanes per point and
// the inverse square roots' Newton refinement) against the springs' forces computed the plain
// way: its spring part at z is each spring's elastic force plus an isotropic damper acting on
// the velocity (z - x)/dt.
#include <gtest/gtest.h>

#include <random>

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

// The spring part of the residual at z for a step that started at x, laid out 3 per point.
Eigen::VectorXd residual(const SpringModel& m, const Eigen::VectorXd& x, const Eigen::VectorXd& z,
                         double dt) {
  SpringKernels kernels(m, true);
  const std::vector<double> x4 = four_per_point(x), z4 = four_per_point(z);
  std::vector<double> constant4(x4.size(), 0.0), out4(x4.size(), 1.0);
  kernels.begin_residual_step(x4.data(), 1.0 / dt, constant4.data());
  kernels.residual(z4.data(), out4.data(), false);
  for (size_t k = 0; k < out4.size(); ++k) out4[k] += constant4[k];
  Eigen::VectorXd out(x.size());
  for (Eigen::Index i = 0; i < x.size() / 3; ++i) {
    for (int c = 0; c < 3; ++c) out[3 * i + c] = out4[4 * i + c];
    EXPECT_EQ(out4[4 * i + 3], 0.0) << "the unused lane of point " << i;
  }
  return out;
}

}  // namespace

TEST(SpringKernels, TheResidualIsTheSpringsForceWithTheStepsDampers) {
  // A clustered ball (surface springs, return springs, clustered spokes) jittered so springs are
  // stretched and compressed, plus one spring with an offset, which takes the other stencil.
  Eigen::VectorXd x;
  SpringModel m = test::clustered_ball(5, x, 2e-3, 2);
  m.springs.push_back(make_spring({{0, 1.0}, {1, -1.0}}, Vec3(2e-3, -1e-3, 4e-3),
                                  SpringFamily::Structural, {50.0, 0.05}, m.rest_positions));
  m.damper_mode = DamperMode::Isotropic;
  std::mt19937 rng(9);
  std::normal_distribution<double> n(0, 5e-4);
  Eigen::VectorXd z = x;
  for (Eigen::Index i = 0; i < z.size(); ++i) z[i] += n(rng);
  for (double dt : {1e-3, 1.0 / 60.0}) {
    SCOPED_TRACE(dt);
    SpringKernels plain(m, true);
    Eigen::VectorXd forces = Eigen::VectorXd::Zero(x.size());
    const Eigen::VectorXd v = (z - x) / dt;
    plain.add_forces(z.data(), v.data(), DamperMode::Isotropic, forces.data());
    const Eigen::VectorXd r = residual(m, x, z, dt);
    EXPECT_GT(forces.norm(), 0);
    EXPECT_LT((r - forces).norm(), 1e-11 * forces.norm());
  }
}

TEST(SpringKernels, TheResidualLeavesOutOnlyTheReturnSprings) {
  // A model of return springs alone has no spring term; one structural spring brings it back.
  Eigen::VectorXd x;
  SpringModel m = test::clustered_ball(6, x, 1e-3, 1);
  std::vector<Spring> returns;
  for (const Spring& s : m.springs)
    if (s.family == SpringFamily::Return) returns.push_back(s);
  ASSERT_FALSE(returns.empty());
  m.springs = returns;
  m.clusters = 0;
  const Eigen::VectorXd z = x + Eigen::VectorXd::Constant(x.size(), 1e-3);
  EXPECT_EQ(residual(m, x, z, 1e-3).norm(), 0.0);
  m.springs.push_back(make_spring({{0, 1.0}, {1, -1.0}}, Vec3::Zero(), SpringFamily::Structural,
                                  {50.0, 0.0}, m.rest_positions));
  EXPECT_GT(residual(m, x, z, 1e-3).norm(), 0.0);
}
