// Quadratic (10-node) tetrahedra: the mesh's midpoints, forces and stiffness against finite
// differences, the patch test, an exact volume under a quadratic map, and a cantilever, where
// they come far closer to beam theory than linear tets on the same cells.

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "medspring/fem/fem_model.hpp"

namespace medspring {
namespace {

const Lame kTissue = lame_from_young(5e3, 0.45);

QuadraticTetMesh box10(const Vec3& hi, const Vec3i& cells) {
  return quadratic_tet_mesh(box_tet_mesh(Vec3::Zero(), hi, cells), "box");
}

TEST(QuadraticMesh, PutsOneNodeAtTheMidpointOfEachEdgeAfterTheCorners) {
  const TetMesh linear = box_tet_mesh(Vec3::Zero(), Vec3(0.02, 0.01, 0.01), Vec3i(2, 1, 1));
  const QuadraticTetMesh q = quadratic_tet_mesh(linear, "box");
  std::map<std::pair<int, int>, int> edges;
  for (const Tet& t : linear.tets)
    for (const auto& e : kTet10Edges) edges.emplace(std::minmax(t[e[0]], t[e[1]]), 0);
  EXPECT_EQ(q.num_nodes(), linear.num_nodes() + static_cast<int>(edges.size()));
  for (int i = 0; i < linear.num_nodes(); ++i) EXPECT_EQ(q.nodes[i], linear.nodes[i]);
  ASSERT_EQ(q.tets.size(), linear.tets.size());
  for (size_t t = 0; t < q.tets.size(); ++t)
    for (int e = 0; e < 6; ++e) {
      const int a = q.tets[t][kTet10Edges[e][0]], b = q.tets[t][kTet10Edges[e][1]];
      EXPECT_EQ(a, linear.tets[t][kTet10Edges[e][0]]);
      EXPECT_LT((q.nodes[q.tets[t][4 + e]] - 0.5 * (q.nodes[a] + q.nodes[b])).norm(), 1e-15);
      int& seen = edges[std::minmax(a, b)];
      EXPECT_TRUE(seen == 0 || seen == q.tets[t][4 + e]) << "one midpoint per edge";
      seen = q.tets[t][4 + e];
    }
  ASSERT_EQ(q.boundary.size(), linear.boundary.size());
  const std::vector<Face> split = split_quadratic_faces(q.boundary);
  ASSERT_EQ(split.size(), 4 * q.boundary.size());
  double area = 0, split_area = 0;
  for (const Face& f : linear.boundary)
    area += (q.nodes[f[1]] - q.nodes[f[0]]).cross(q.nodes[f[2]] - q.nodes[f[0]]).norm() / 2;
  for (const Face& f : split)
    split_area += (q.nodes[f[1]] - q.nodes[f[0]]).cross(q.nodes[f[2]] - q.nodes[f[0]]).norm() / 2;
  EXPECT_NEAR(split_area, area, 1e-12 * area);
}

TEST(QuadraticMesh, FaceLoadsIntegrateALinearTraction) {
  // Both rules give the traction's resultant and its moment about any point exactly.
  const double A = 0.3;
  const std::array<Vec3, 3> corner = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  const std::array<Vec3, 3> t = {Vec3(1, 2, 3), Vec3(-2, 0.5, 1), Vec3(0.3, -1, 2)};
  const Vec3 resultant = A / 3 * (t[0] + t[1] + t[2]);
  const std::array<Vec3, 3> lin = linear_face_loads(A, t);
  const std::array<Vec3, 6> quad = quadratic_face_loads(A, t);
  Vec3 sum_lin = Vec3::Zero(), sum_quad = Vec3::Zero(), m_lin = Vec3::Zero(), m_quad = Vec3::Zero();
  for (int k = 0; k < 3; ++k) {
    sum_lin += lin[k];
    m_lin += corner[k].cross(lin[k]);
    sum_quad += quad[k] + quad[3 + k];
    m_quad +=
        corner[k].cross(quad[k]) + (0.5 * (corner[k] + corner[(k + 1) % 3])).cross(quad[3 + k]);
  }
  EXPECT_LT((sum_lin - resultant).norm(), 1e-14);
  EXPECT_LT((sum_quad - resultant).norm(), 1e-14);
  EXPECT_LT((m_quad - m_lin).norm(), 1e-14) << "the same first moment";
  // A uniform traction loads only the midpoints of a 6-node face.
  const std::array<Vec3, 6> uniform =
      quadratic_face_loads(A, {Vec3::UnitZ(), Vec3::UnitZ(), Vec3::UnitZ()});
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(uniform[k].norm(), 1e-15);
    EXPECT_NEAR(uniform[3 + k].z(), A / 3, 1e-15);
  }
}

TEST(QuadraticFem, ForcesAndStiffnessMatchFiniteDifferences) {
  const QuadraticTetMesh mesh = box10(Vec3(0.02, 0.01, 0.015), Vec3i(1, 1, 1));
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 5e-4);
  for (Material m : {Material::NeoHookean, Material::NeoHookeanIsochoric, Material::Corotational}) {
    const FemModel fem(mesh, m, kTissue, "box");
    ASSERT_EQ(fem.nodes_per_tet(), 10);
    Eigen::VectorXd x = fem.rest_positions();
    for (int i = 0; i < x.size(); ++i) x[i] += n(rng);
    ASSERT_GT(fem.min_jacobian(x), 0.2);
    Eigen::VectorXd g, gp, gm;
    fem.gradient(x, g);
    const Eigen::MatrixXd h(fem.hessian(x, false));
    const double step = 1e-7;
    for (int c = 0; c < x.size(); ++c) {
      Eigen::VectorXd xp = x, xm = x;
      xp[c] += step;
      xm[c] -= step;
      EXPECT_NEAR(g[c], (fem.energy(xp) - fem.energy(xm)) / (2 * step), 1e-6 * g.norm())
          << material_name(m) << " coordinate " << c;
      fem.gradient(xp, gp);
      fem.gradient(xm, gm);
      EXPECT_LT((h.col(c) - (gp - gm) / (2 * step)).norm(), 1e-5 * h.norm())
          << material_name(m) << " column " << c;
    }
    EXPECT_GE(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Eigen::MatrixXd(fem.hessian(x, true)))
                  .eigenvalues()
                  .minCoeff(),
              -1e-9 * h.norm());
  }
}

TEST(QuadraticFem, ResultsDoNotDependOnTheThreadCount) {
  const QuadraticTetMesh mesh = box10(Vec3(0.02, 0.01, 0.015), Vec3i(3, 2, 2));
  FemModel one(mesh, Material::NeoHookeanIsochoric, kTissue, "box"), two = one;
  two.set_threads(2);
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0, 2e-4);
  Eigen::VectorXd x = one.rest_positions();
  for (int i = 0; i < x.size(); ++i) x[i] += n(rng);
  EXPECT_EQ(one.energy(x), two.energy(x));
  Eigen::VectorXd g1, g2;
  one.gradient(x, g1);
  two.gradient(x, g2);
  EXPECT_EQ(g1, g2);
  const Eigen::SparseMatrix<double> h1 = one.hessian(x, false), h2 = two.hessian(x, false);
  ASSERT_EQ(h1.nonZeros(), h2.nonZeros());
  EXPECT_TRUE(std::equal(h1.valuePtr(), h1.valuePtr() + h1.nonZeros(), h2.valuePtr()));
}

TEST(QuadraticFem, VolumeIsExactUnderAQuadraticMap) {
  // x = X + c X_x^2 e_x: det F = 1 + 2 c X_x, so the volume is V (1 + c a) on [0, a] x ...;
  // quadratic tets carry the map exactly, and their volume rule integrates det F exactly.
  const Vec3 hi(0.02, 0.01, 0.015);
  const QuadraticTetMesh mesh = box10(hi, Vec3i(2, 1, 2));
  const FemModel fem(mesh, Material::NeoHookean, kTissue, "box");
  const double c = 10;  // 1/m: up to 40% stretch at the far end
  Eigen::VectorXd x = fem.rest_positions();
  for (int i = 0; i < mesh.num_nodes(); ++i) x[3 * i] += c * x[3 * i] * x[3 * i];
  const double V = hi.prod();
  EXPECT_NEAR(fem.volume(fem.rest_positions()), V, 1e-15);
  EXPECT_NEAR(fem.volume(x), V * (1 + c * hi.x()), 1e-15);
}

TEST(QuadraticFem, PatchTestReproducesAnAffineDeformationExactly) {
  const QuadraticTetMesh mesh = box10(Vec3(0.03, 0.03, 0.03), Vec3i(2, 2, 2));
  Mat3 A;
  A << 1.25, 0.15, 0.0, -0.1, 0.85, 0.2, 0.05, 0.0, 1.1;
  const Vec3 c(0.004, -0.002, 0.001);
  StaticLoads loads;
  for (int i = 0; i < mesh.num_nodes(); ++i) {
    const Vec3& X = mesh.nodes[i];
    if ((X.array() < 1e-9).any() || (X.array() > 0.03 - 1e-9).any()) {
      loads.fixed.push_back(i);
      loads.targets.push_back(A * X + c);
    }
  }
  ASSERT_LT(static_cast<int>(loads.fixed.size()), mesh.num_nodes());
  const FemModel fem(mesh, Material::NeoHookeanIsochoric, kTissue, "cube");
  const StaticResult r = solve_static(fem, loads, fem.rest_positions(), {}, "patch test");
  EXPECT_TRUE(r.converged);
  for (int i = 0; i < mesh.num_nodes(); ++i)
    EXPECT_LT((r.x.segment<3>(3 * i) - (A * mesh.nodes[i] + c)).norm(), 1e-9) << "node " << i;
}

// The tip's mean deflection of a cantilever (0.1 x 0.01 x 0.01 m, E 100 kPa, nu 0, held at
// x = 0) under a tip load P spread as a uniform traction over the tip face.
double quadratic_cantilever_tip(const Vec3i& cells, double P) {
  const double L = 0.1, h = 0.01;
  const QuadraticTetMesh mesh = box10(Vec3(L, h, h), cells);
  const FemModel fem(mesh, Material::Corotational, lame_from_young(1e5, 0.0), "beam");
  StaticLoads loads;
  loads.force = Eigen::VectorXd::Zero(3 * mesh.num_nodes());
  std::vector<char> on_tip(mesh.num_nodes(), 0);
  for (int i = 0; i < mesh.num_nodes(); ++i) {
    if (mesh.nodes[i].x() < 1e-9) {
      loads.fixed.push_back(i);
      loads.targets.push_back(mesh.nodes[i]);
    }
    on_tip[i] = mesh.nodes[i].x() > L - 1e-9;
  }
  const Vec3 traction(0, 0, -P / (h * h));
  for (const Face6& f : mesh.boundary) {
    if (!on_tip[f[0]] || !on_tip[f[1]] || !on_tip[f[2]]) continue;
    const double area =
        (mesh.nodes[f[1]] - mesh.nodes[f[0]]).cross(mesh.nodes[f[2]] - mesh.nodes[f[0]]).norm() / 2;
    const std::array<Vec3, 6> load = quadratic_face_loads(area, {traction, traction, traction});
    for (int k = 0; k < 6; ++k) loads.force.segment<3>(3 * f[k]) += load[k];
  }
  const StaticResult r = solve_static(fem, loads, fem.rest_positions(), {}, "cantilever");
  EXPECT_TRUE(r.converged);
  double w = 0;
  int count = 0;
  for (int i = 0; i < mesh.num_nodes(); ++i)
    if (on_tip[i]) {
      w += r.x[3 * i + 2] - mesh.nodes[i].z();
      ++count;
    }
  return -w / count;
}

TEST(QuadraticFem, CantileverComesCloseToBeamTheoryOnFewCells) {
  // Linear tets on 20 x 2 x 2 cells give 55% of the deflection (test_statics.cpp); quadratic
  // ones on the same cells, within a few percent of Timoshenko's beam.
  const double L = 0.1, h = 0.01, E = 1e5, I = h * h * h * h / 12;
  const double P = 3 * E * I * 1e-4 / (L * L * L);  // Euler-Bernoulli tip: 0.1 mm
  const double want = P * L * L * L / (3 * E * I) + P * L / (5.0 / 6.0 * E / 2 * h * h);
  const double tip = quadratic_cantilever_tip(Vec3i(20, 2, 2), P);
  EXPECT_GT(tip, 0.95 * want) << "tip " << tip << " want " << want;
  EXPECT_LT(tip, 1.02 * want) << "tip " << tip << " want " << want;
}

}  // namespace
}  // namespace medspring
