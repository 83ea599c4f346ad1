// The low-rank part of the interior preconditioner (LowRankCorrection): the clustered springs'
// k A^T A with U J^-1 U^T subtracted is the Hessian with each cluster's rotation eliminated, so
// turning a cluster with its points costs nothing; the volume term adds coef u u^T; and Woodbury's
// solve inverts that product, in any layout of the rows.
#include <gtest/gtest.h>

#include <memory>

#include "medspring/solve/low_rank_correction.hpp"
#include "model/clustered_ball.hpp"

using namespace medspring;

namespace {

// The clustered springs' k A^T A (one value per pair of points: x, y and z alike) plus `shift` I.
Eigen::SparseMatrix<double> clustered_stiffness(const SpringModel& m, double shift) {
  std::vector<Eigen::Triplet<double>> t;
  for (int i = 0; i < m.num_points(); ++i) t.emplace_back(i, i, shift);
  for (const Spring& s : m.springs)
    if (s.cluster >= 0)
      for (int a = 0; a < s.count; ++a)
        for (int b = 0; b < s.count; ++b)
          t.emplace_back(s.points[a], s.points[b], s.stiffness * s.weights[a] * s.weights[b]);
  Eigen::SparseMatrix<double> P(m.num_points(), m.num_points());
  P.setFromTriplets(t.begin(), t.end());
  return P;
}

// P v for v laid out 3 per point.
Eigen::VectorXd times(const Eigen::SparseMatrix<double>& P, const Eigen::VectorXd& v) {
  using Rows3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
  const Rows3 pv = P * Eigen::Map<const Rows3>(v.data(), P.rows(), 3);
  return Eigen::Map<const Eigen::VectorXd>(pv.data(), v.size());
}

const auto clustered = [](const Spring& s) { return s.cluster >= 0; };

std::vector<int> identity(int n) {
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[i] = i;
  return order;
}

// A solve with P in place on vectors laid out 4 per row, row r of P at row order[r].
auto layout_solve(const Eigen::SparseMatrix<double>& P, const std::vector<int>& order) {
  return [&P, &order,
          factor =
              std::make_shared<Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>>>(P)](double* v4) {
    const int rows = static_cast<int>(P.rows());
    Eigen::MatrixX3d b(rows, 3);
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < 3; ++c) b(r, c) = v4[4 * order[r] + c];
    const Eigen::MatrixX3d y = factor->solve(b);
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < 3; ++c) v4[4 * order[r] + c] = y(r, c);
  };
}

}  // namespace

TEST(LowRankCorrection, TurningAClusterWithItsPointsCostsNothing) {
  Eigen::VectorXd x;
  const SpringModel m = test::clustered_ball(3, x, 0.0, 2);
  const int n = m.num_points();
  const std::vector<int> all = identity(n);
  const double shift = 1.0;  // against k of 400 and more: P stays definite, the modes show
  const Eigen::SparseMatrix<double> P = clustered_stiffness(m, shift);
  LowRankCorrection correction;
  ASSERT_TRUE(correction.build(m, all, n, P, all, clustered, {}, 0.0));
  const Vec3 axis = Vec3(0.3, -0.5, 0.8).normalized();
  Eigen::VectorXd turn(3 * n), stretch(3 * n);
  for (int i = 0; i < n; ++i) {
    turn.segment<3>(3 * i) = axis.cross(Vec3(m.rest_positions.segment<3>(3 * i)));
    stretch.segment<3>(3 * i) = m.rest_positions.segment<3>(3 * i);  // every spoke lengthens
  }
  Eigen::VectorXd a_turn = times(P, turn), a_stretch = times(P, stretch);
  const double plain_turn = (a_turn - shift * turn).norm();
  ASSERT_GT(plain_turn, 100 * shift * turn.norm());  // k A^T A resists the turn
  correction.add_product(turn.data(), a_turn.data());
  correction.add_product(stretch.data(), a_stretch.data());
  EXPECT_LT((a_turn - shift * turn).norm(), 1e-9 * plain_turn);
  // A stretch is no turn: it keeps all of its stiffness.
  EXPECT_LT((a_stretch - times(P, stretch)).norm(), 1e-9 * a_stretch.norm());
  // Once the cluster has turned by R, turns about the turned shape are the free ones.
  const std::vector<Mat3> R = {
      Eigen::AngleAxisd(0.7, Vec3(1, 2, -1).normalized()).toRotationMatrix()};
  Eigen::VectorXd turned(3 * n);
  for (int i = 0; i < n; ++i)
    turned.segment<3>(3 * i) = axis.cross(R[0] * Vec3(m.rest_positions.segment<3>(3 * i)));
  Eigen::VectorXd a_turned = times(P, turned), at_rest = a_turned;
  correction.add_product(turned.data(), at_rest.data());
  correction.set_rotations(R);
  correction.add_product(turned.data(), a_turned.data());
  EXPECT_LT((a_turned - shift * turned).norm(), 1e-9 * plain_turn);
  EXPECT_GT((at_rest - shift * turned).norm(),
            0.1 * plain_turn);  // the rest's correction misses it
}

TEST(LowRankCorrection, TheSolveInvertsTheCorrectedProduct) {
  Eigen::VectorXd x;
  const SpringModel m = test::clustered_ball(4, x, 0.0, 1);
  const int n = m.num_points();
  // Point 2 held: its row is left out, as the solver does for grasped points.
  std::vector<int> row(n);
  int rows = 0;
  for (int i = 0; i < n; ++i) row[i] = i == 2 ? -1 : rows++;
  std::vector<Eigen::Triplet<double>> t;
  const Eigen::SparseMatrix<double> full = clustered_stiffness(m, 5.0);
  for (int k = 0; k < full.outerSize(); ++k)
    for (Eigen::SparseMatrix<double>::InnerIterator it(full, k); it; ++it)
      if (row[it.row()] >= 0 && row[it.col()] >= 0)
        t.emplace_back(row[it.row()], row[it.col()], it.value());
  Eigen::SparseMatrix<double> P(rows, rows);
  P.setFromTriplets(t.begin(), t.end());
  // The rows laid out in reverse, as a factor's order would shuffle them; and a volume term
  // (u any smooth field), stiff against P.
  std::vector<int> order(rows);
  for (int r = 0; r < rows; ++r) order[r] = rows - 1 - r;
  std::vector<double> u(3 * rows);
  for (int k = 0; k < 3 * rows; ++k) u[k] = std::cos(0.3 * k);
  const double coef = 50.0;
  const auto solve_p = layout_solve(P, order);
  Eigen::VectorXd r = Eigen::VectorXd::LinSpaced(3 * rows, -1.0, 2.0).array().sin();
  for (const bool volume : {false, true}) {
    SCOPED_TRACE(volume ? "clusters and the volume term" : "clusters");
    LowRankCorrection correction;
    ASSERT_TRUE(correction.build(m, row, rows, P, order, clustered,
                                 volume ? u : std::vector<double>{}, volume ? coef : 0.0));
    // A^-1 r by the correction, and A times it back.
    const auto solved_and_back = [&](Eigen::VectorXd& y) {
      y = r;
      correction.solve(y.data(), solve_p);
      Eigen::VectorXd back = times(P, y);
      correction.add_product(y.data(), back.data());
      return back;
    };
    Eigen::VectorXd y;
    EXPECT_LT((solved_and_back(y) - r).norm(), 1e-9 * r.norm());
    if (volume) {
      // The product holds coef u u^T: A y less the clusters' product is P y + coef u (u . y).
      LowRankCorrection clusters_only;
      ASSERT_TRUE(clusters_only.build(m, row, rows, P, order, clustered, {}, 0.0));
      Eigen::VectorXd with = Eigen::VectorXd::Zero(3 * rows), without = with;
      correction.add_product(y.data(), with.data());
      clusters_only.add_product(y.data(), without.data());
      const Eigen::Map<const Eigen::VectorXd> uv(u.data(), 3 * rows);
      EXPECT_LT((with - without - coef * uv.dot(y) * uv).norm(), 1e-9 * with.norm());
    }
    // The same about a turned cluster (exact for one cluster; between clusters M's blocks assume
    // they turned alike).
    correction.set_rotations(
        {Eigen::AngleAxisd(1.1, Vec3(0.2, -1, 0.4).normalized()).toRotationMatrix()});
    Eigen::VectorXd y_turned;
    EXPECT_LT((solved_and_back(y_turned) - r).norm(), 1e-9 * r.norm());
    // Without the correction the plain solve is far off: the cluster's turns are the slow modes.
    Eigen::VectorXd plain = r;
    LowRankCorrection none;
    EXPECT_FALSE(none.build(
        m, row, rows, P, order, [](const Spring&) { return false; }, {}, 0.0));
    none.solve(plain.data(), solve_p);
    EXPECT_GT((plain - y).norm(), 1e-3 * y.norm());
  }
}

TEST(LowRankCorrection, AModelWithoutClustersOrVolumeHasNothingToCorrect) {
  Eigen::VectorXd x;
  SpringModel m = test::clustered_ball(5, x, 0.0, 1);
  const int n = m.num_points();
  const std::vector<int> all = identity(n);
  const Eigen::SparseMatrix<double> P = clustered_stiffness(m, 1.0);
  LowRankCorrection correction;
  EXPECT_FALSE(correction.build(
      m, all, n, P, all, [](const Spring&) { return false; }, {}, 0.0));
  EXPECT_TRUE(correction.empty());
  // Its solve is P's alone, and its product adds nothing.
  Eigen::VectorXd y = Eigen::VectorXd::LinSpaced(3 * n, 0.5, 1.5),
                  out = Eigen::VectorXd::Zero(3 * n);
  const Eigen::VectorXd r = y;
  correction.solve(y.data(), layout_solve(P, all));
  EXPECT_LT((times(P, y) - r).norm(), 1e-9 * r.norm());
  correction.add_product(y.data(), out.data());
  EXPECT_EQ(out, Eigen::VectorXd::Zero(3 * n));
  // A volume term alone is a correction of rank one.
  std::vector<double> u(3 * n, 1.0);
  EXPECT_TRUE(correction.build(
      m, all, n, P, all, [](const Spring&) { return false; }, u, 2.0));
  EXPECT_FALSE(correction.empty());
}
