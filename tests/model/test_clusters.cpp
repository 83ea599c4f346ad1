// Spring clusters (shape-matched spokes): the best rotation, its derivative, and a clustered
// model's energy, forces and stiffness against finite differences and rigid motions.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <array>
#include <random>

#include "medspring/model/cluster_rotation.hpp"
#include "medspring/model/spring_forces.hpp"
#include "model/clustered_ball.hpp"
#include "model/finite_differences.hpp"

using namespace medspring;

namespace {

Mat3 random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

Mat3 random_spd(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  Mat3 A;
  for (int i = 0; i < 9; ++i) A(i) = u(rng);
  return Mat3::Identity() + 0.5 * (A + A.transpose());
}

}  // namespace

TEST(ClusterRotation, BestRotationIsThePolarFactor) {
  std::mt19937 rng(11);
  for (int t = 0; t < 20; ++t) {
    const Mat3 R = random_rotation(rng);
    const Mat3 got = best_rotation(R * random_spd(rng));
    EXPECT_LT((got - R).norm(), 1e-10);
  }
  EXPECT_EQ(best_rotation(Mat3::Zero()), Mat3::Identity());
}

TEST(ClusterRotation, AReflectionStillGivesAProperRotationThatBeatsOthers) {
  std::mt19937 rng(12);
  for (int t = 0; t < 20; ++t) {
    Mat3 F = random_rotation(rng) * random_spd(rng);
    F.col(0) = -F.col(0);  // det < 0: no rotation reaches it
    const Mat3 R = best_rotation(F);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-10);
    EXPECT_LT((R.transpose() * R - Mat3::Identity()).norm(), 1e-10);
    for (int k = 0; k < 50; ++k)
      EXPECT_GE((R.transpose() * F).trace(),
                (random_rotation(rng).transpose() * F).trace() - 1e-12);
  }
}

TEST(ClusterRotation, BestRotationMatchesTheSignedSvdOnHardClusters) {
  // The closed form squares F: check it against Jacobi's SVD where that hurts most. Planar
  // clusters (spokes in one plane: sigma_3 = 0), equal singular values (spokes evenly around),
  // nearly collinear ones (sigma_2 tiny: the SVD's fallback) and reflections.
  std::mt19937 rng(14);
  auto reference = [](const Mat3& F) {
    Eigen::JacobiSVD<Mat3> svd(F, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Mat3 U = svd.matrixU();
    if ((U * svd.matrixV().transpose()).determinant() < 0) U.col(2) = -U.col(2);
    return Mat3(U * svd.matrixV().transpose());
  };
  for (int t = 0; t < 40; ++t) {
    const Mat3 A = random_rotation(rng), B = random_rotation(rng);
    const std::array<Vec3, 5> sigmas = {Vec3(2, 1, 0), Vec3(1, 1, 0.2), Vec3(1, 1, 1),
                                        Vec3(1, 1e-9, 0), Vec3(3, 2, -1)};
    for (const Vec3& sigma : sigmas) {
      const Mat3 F = A * sigma.asDiagonal() * B.transpose();
      const Mat3 R = best_rotation(F);
      EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
      if (sigma[1] > 1e-6) {
        EXPECT_LT((R - reference(F)).norm(), 1e-12) << sigma.transpose();
      }
      // Collinear springs leave a turn about their line free: any maximiser of tr(R^T F) will do.
      EXPECT_NEAR((R.transpose() * F).trace(), (reference(F).transpose() * F).trace(), 1e-12)
          << sigma.transpose();
    }
  }
}

TEST(ClusterRotation, RefinementConvergesToTheBestRotation) {
  std::mt19937 rng(13);
  for (int t = 0; t < 20; ++t) {
    const Mat3 R = random_rotation(rng);
    const Mat3 F = R * random_spd(rng);
    // Start 0.3 rad off, as an iterate one solver iteration old might be.
    Eigen::Quaterniond q(Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized()) * R);
    const double before = (q.toRotationMatrix() - R).norm();
    refine_rotation(F, q, 1);
    const double after_one = (q.toRotationMatrix() - R).norm();
    refine_rotation(F, q, 10);
    EXPECT_LT(after_one, before);
    EXPECT_LT((q.toRotationMatrix() - R).norm(), 1e-8);
  }
}

TEST(ClusterRotation, RotationCurvatureMatchesFiniteDifferences) {
  // phi(F) = tr(R(F)^T F) with R the best rotation: its second difference along dF is the
  // curvature's three rank-one terms (what the static solver's low-rank part adds per cluster).
  std::mt19937 rng(14);
  std::uniform_real_distribution<double> u(-1, 1);
  const auto phi = [](const Mat3& F) { return (best_rotation(F).transpose() * F).trace(); };
  for (int t = 0; t < 20; ++t) {
    const Mat3 F = random_rotation(rng) * random_spd(rng);
    Mat3 dF;
    for (int i = 0; i < 9; ++i) dF(i) = u(rng);
    const double h = 1e-4;
    const double fd = (phi(F + h * dF) - 2 * phi(F) + phi(F - h * dF)) / (h * h);
    const RotationCurvature c = rotation_curvature(F);
    double exact = 0;
    for (int p = 0; p < 3; ++p) {
      const int i = RotationCurvature::kPairs[p][0], j = RotationCurvature::kPairs[p][1];
      const double a = c.U.col(i).dot(dF * c.V.col(j)) - c.U.col(j).dot(dF * c.V.col(i));
      exact += c.weight[p] * a * a;
    }
    EXPECT_NEAR(fd, exact, 1e-5 * (1 + std::abs(exact))) << "trial " << t;
  }
}

TEST(ClusteredSprings, ModelIsValidAndAtRestInEquilibrium) {
  Eigen::VectorXd x;
  SpringModel m = test::clustered_ball(1, x);
  EXPECT_EQ(validate_model(m), "");
  Eigen::VectorXd f = Eigen::VectorXd::Zero(x.size());
  add_elastic_forces(m, m.rest_positions, f);
  EXPECT_LT(f.cwiseAbs().maxCoeff(), 1e-12);
  // A rest vector that is not the spring's rest stencil, or a cluster out of range, is refused.
  SpringModel bad = m;
  bad.springs.back().rest_vector.x() += 1e-3;
  EXPECT_NE(validate_model(bad).find("rest vector"), std::string::npos);
  bad = m;
  bad.springs.back().cluster = 1;
  EXPECT_NE(validate_model(bad).find("cluster 1 of 1"), std::string::npos);
}

TEST(ClusteredSprings, RigidMotionCostsNothing) {
  Eigen::VectorXd x;
  const SpringModel m = test::clustered_ball(2, x);
  std::mt19937 rng(3);
  const Mat3 R = random_rotation(rng);
  Eigen::VectorXd y = m.rest_positions;
  for (int i = 0; i < m.num_points(); ++i)
    y.segment<3>(3 * i) = R * y.segment<3>(3 * i) + Vec3(0.01, 0.02, -0.03);
  // The return springs hold the organ in place; the clustered springs alone do not resist.
  double clustered = 0;
  const std::vector<Mat3> rot = cluster_rotations(m, y);
  for (const Spring& s : m.springs)
    if (s.cluster >= 0)
      clustered += 0.5 * s.stiffness * (s.vector(y) - rot[s.cluster] * s.rest_vector).squaredNorm();
  EXPECT_LT(clustered, 1e-20);
  EXPECT_LT((rot[0] - R).norm(), 1e-10);
}

TEST(ClusteredSprings, ForcesAreMinusTheEnergyGradient) {
  Eigen::VectorXd x;
  const SpringModel m = test::clustered_ball(4, x);
  test::expect_forces_are_minus_the_energy_gradient(m, x, 1);
}

TEST(ClusteredSprings, StiffnessIsTheForceJacobianWithTheRotationsCoupling) {
  Eigen::VectorXd x;
  const SpringModel m = test::clustered_ball(5, x, 4e-3);
  const Eigen::MatrixXd K(stiffness_matrix(m, x, false));
  EXPECT_LT((K - K.transpose()).norm(), 1e-7 * K.norm());
  const Eigen::MatrixXd P(stiffness_matrix(m, x, true));
  const double h = 1e-7;
  double coupling = 0;
  for (int j = 0; j < x.size(); ++j) {
    Eigen::VectorXd xp = x, xm = x, fp = Eigen::VectorXd::Zero(x.size()), fm = fp;
    xp[j] += h;
    xm[j] -= h;
    add_elastic_forces(m, xp, fp);
    add_elastic_forces(m, xm, fm);
    const Eigen::VectorXd col = -(fp - fm) / (2 * h);
    EXPECT_LT((K.col(j) - col).norm(), 1e-5 * std::max(1.0, col.norm())) << j;
    coupling = std::max(coupling, (P.col(j) - col).norm() / std::max(1.0, col.norm()));
  }
  EXPECT_GT(coupling, 1e-3);  // the projection really drops something: the test can fail
  // Dropping the coupling leaves a positive semi-definite matrix.
  EXPECT_GE(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(P).eigenvalues().minCoeff(), -1e-9);
}
