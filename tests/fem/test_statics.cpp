// The static solver and the finite elements against known answers: the patch test, a
// cantilever against beam theory, uniaxial compression against the analytic neo-Hookean
// stress, a probe's contact in equilibrium, and the assembled forces and stiffness against
// finite differences.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "../model/clustered_ball.hpp"
#include "expect_input_error.hpp"
#include "medspring/fem/fem_model.hpp"
#include "medspring/model/spring_forces.hpp"

namespace medspring {
namespace {

const Material kMaterials[] = {Material::NeoHookean, Material::NeoHookeanIsochoric,
                               Material::Corotational};

std::vector<int> nodes_where(const TetMesh& mesh, const std::function<bool(const Vec3&)>& pick) {
  std::vector<int> out;
  for (int i = 0; i < mesh.num_nodes(); ++i)
    if (pick(mesh.nodes[i])) out.push_back(i);
  return out;
}

// The consistent nodal loads of a uniform traction on the boundary faces whose every node
// `pick`s: each node takes a third of its triangles' areas.
Eigen::VectorXd traction_load(const TetMesh& mesh, const std::function<bool(const Vec3&)>& pick,
                              const Vec3& total) {
  Eigen::VectorXd w = Eigen::VectorXd::Zero(mesh.num_nodes());
  for (const Face& f : mesh.boundary) {
    if (!pick(mesh.nodes[f[0]]) || !pick(mesh.nodes[f[1]]) || !pick(mesh.nodes[f[2]])) continue;
    const double area =
        0.5 *
        (mesh.nodes[f[1]] - mesh.nodes[f[0]]).cross(mesh.nodes[f[2]] - mesh.nodes[f[0]]).norm();
    for (int k = 0; k < 3; ++k) w[f[k]] += area / 3;
  }
  Eigen::VectorXd force = Eigen::VectorXd::Zero(3 * mesh.num_nodes());
  for (int i = 0; i < mesh.num_nodes(); ++i) force.segment<3>(3 * i) = w[i] / w.sum() * total;
  return force;
}

// The body standing on its bottom face (z = 0), held in place.
StaticLoads held_at_the_bottom(const TetMesh& mesh) {
  StaticLoads loads;
  loads.fixed = nodes_where(mesh, [](const Vec3& X) { return X.z() < 1e-9; });
  for (int i : loads.fixed) loads.targets.push_back(mesh.nodes[i]);
  return loads;
}

TEST(FemModel, ForcesAndStiffnessMatchFiniteDifferences) {
  const TetMesh mesh = box_tet_mesh(Vec3::Zero(), Vec3(0.02, 0.01, 0.015), Vec3i(2, 1, 2));
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0, 1e-3);
  for (Material m : kMaterials) {
    const FemModel fem(mesh, m, lame_from_young(5e3, 0.45), "box");
    Eigen::VectorXd x = fem.rest_positions();
    for (int i = 0; i < x.size(); ++i) x[i] += n(rng);
    Eigen::VectorXd g, gp, gm;
    fem.gradient(x, g);
    const Eigen::SparseMatrix<double> h = fem.hessian(x, false);
    const double step = 1e-7;
    for (int c = 0; c < x.size(); ++c) {
      Eigen::VectorXd xp = x, xm = x;
      xp[c] += step;
      xm[c] -= step;
      EXPECT_NEAR(g[c], (fem.energy(xp) - fem.energy(xm)) / (2 * step), 1e-6 * g.norm())
          << material_name(m) << " coordinate " << c;
      fem.gradient(xp, gp);
      fem.gradient(xm, gm);
      const Eigen::VectorXd col = h.col(c);
      EXPECT_LT((col - (gp - gm) / (2 * step)).norm(), 1e-5 * Eigen::MatrixXd(h).norm())
          << material_name(m) << " column " << c;
    }
    // The projected stiffness is positive semidefinite.
    EXPECT_GE(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Eigen::MatrixXd(fem.hessian(x, true)))
                  .eigenvalues()
                  .minCoeff(),
              -1e-9 * Eigen::MatrixXd(h).norm());
  }
}

TEST(FemModel, ResultsDoNotDependOnTheThreadCount) {
  const TetMesh mesh = box_tet_mesh(Vec3::Zero(), Vec3(0.02, 0.01, 0.015), Vec3i(6, 3, 5));
  std::mt19937 rng(2);
  std::normal_distribution<double> n(0, 2e-4);  // a fifth of an element: none inverts
  FemModel one(mesh, Material::NeoHookean, lame_from_young(5e3, 0.45), "box"), two = one;
  two.set_threads(2);
  Eigen::VectorXd x = one.rest_positions();
  for (int i = 0; i < x.size(); ++i) x[i] += n(rng);
  ASSERT_GT(one.min_jacobian(x), 0);
  EXPECT_EQ(one.energy(x), two.energy(x));
  Eigen::VectorXd g1, g2;
  one.gradient(x, g1);
  two.gradient(x, g2);
  EXPECT_EQ(g1, g2);
  for (bool project : {false, true}) {
    const Eigen::SparseMatrix<double> h1 = one.hessian(x, project), h2 = two.hessian(x, project);
    ASSERT_EQ(h1.nonZeros(), h2.nonZeros());
    EXPECT_TRUE(std::equal(h1.valuePtr(), h1.valuePtr() + h1.nonZeros(), h2.valuePtr()));
    // One pattern at every state: the solver analyses it once.
    EXPECT_TRUE(std::equal(h1.innerIndexPtr(), h1.innerIndexPtr() + h1.nonZeros(),
                           one.hessian(one.rest_positions(), project).innerIndexPtr()));
  }
}

TEST(FemModel, VolumeIsTheMeshsAndScalesWithTheCube) {
  const TetMesh mesh = box_tet_mesh(Vec3::Zero(), Vec3(0.02, 0.01, 0.015), Vec3i(3, 2, 2));
  const FemModel fem(mesh, Material::NeoHookean, lame_from_young(5e3, 0.45), "box");
  const Eigen::VectorXd x = fem.rest_positions();
  EXPECT_NEAR(fem.volume(x), 0.02 * 0.01 * 0.015, 1e-18);
  EXPECT_NEAR(fem.volume(1.1 * x), 1.331 * 0.02 * 0.01 * 0.015, 1e-18);
  EXPECT_NEAR(fem.min_jacobian(1.1 * x), 1.331, 1e-12);
}

TEST(Statics, PatchTestReproducesAnAffineDeformationExactly) {
  // Boundary nodes moved by x = A X + c: every linear-tet solution is then that map inside too,
  // for any material, even far from small strains.
  const TetMesh mesh = box_tet_mesh(Vec3::Zero(), Vec3(0.03, 0.03, 0.03), Vec3i(3, 3, 3));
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
  ASSERT_LT(static_cast<int>(loads.fixed.size()), mesh.num_nodes());  // some nodes are interior
  for (Material m : kMaterials) {
    const FemModel fem(mesh, m, lame_from_young(5e3, 0.45), "cube");
    const StaticResult r = solve_static(fem, loads, fem.rest_positions(), {}, "patch test");
    EXPECT_TRUE(r.converged) << material_name(m);
    for (int i = 0; i < mesh.num_nodes(); ++i)
      EXPECT_LT((r.x.segment<3>(3 * i) - (A * mesh.nodes[i] + c)).norm(), 1e-9)
          << material_name(m) << " node " << i;
    // The reactions balance: no external force.
    Vec3 sum = Vec3::Zero();
    for (const Vec3& f : r.reactions) sum += f;
    EXPECT_LT(sum.norm(), 1e-9 * r.reactions.front().norm() * r.reactions.size())
        << material_name(m);
  }
}

// Nominal axial stress and lateral stress of a neo-Hookean solid (either form) stretched by l1
// along z and l2 across it: the energy's derivatives by the principal stretches.
void neo_hookean_uniaxial(Material m, const Lame& p, double l1, double l2, double& axial,
                          double& lateral) {
  const double J = l1 * l2 * l2;
  if (m == Material::NeoHookeanIsochoric) {
    const double c = p.mu * std::pow(J, -2.0 / 3), I1 = l1 * l1 + 2 * l2 * l2;
    const double K = bulk_modulus(p);
    axial = c * (l1 - I1 / (3 * l1)) + K * (J - 1) * J / l1;
    lateral = c * (l2 - I1 / (3 * l2)) + K * (J - 1) * J / l2;
    return;
  }
  const double lnJ = std::log(J);
  axial = p.mu * (l1 - 1 / l1) + p.lambda * lnJ / l1;
  lateral = p.mu * (l2 - 1 / l2) + p.lambda * lnJ / l2;
}

// Bisection for the root of an increasing f on [lo, hi].
template <class F>
double increasing_root(F f, double lo, double hi) {
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) < 0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

TEST(Statics, UniaxialCompressionMatchesTheAnalyticNeoHookeanStress) {
  // A cube on rollers (each face at 0 held in its normal direction only) under a uniform
  // nominal pressure T on top: the stretches must satisfy P_zz = -T and P_xx = P_yy = 0, for
  // both forms of the energy.
  const double a = 0.01;
  const TetMesh mesh = box_tet_mesh(Vec3::Zero(), Vec3(a, a, a), Vec3i(2, 2, 2));
  const Lame lame = lame_from_young(5e3, 0.45);
  for (Material m : {Material::NeoHookean, Material::NeoHookeanIsochoric}) {
    const FemModel fem(mesh, m, lame, "cube");
    for (double T : {300.0, 1200.0}) {  // pascals: about 6% and 25% strain
      StaticLoads loads;
      for (int i = 0; i < mesh.num_nodes(); ++i)
        for (int axis = 0; axis < 3; ++axis)
          if (mesh.nodes[i][axis] < 1e-9) loads.fixed_coords.push_back(3 * i + axis);
      loads.force = traction_load(
          mesh, [&](const Vec3& X) { return X.z() > a - 1e-9; }, Vec3(0, 0, -T * a * a));
      StaticOptions options;
      options.tolerance = 1e-10;
      const StaticResult r = solve_static(fem, loads, fem.rest_positions(), options, "compression");
      ASSERT_TRUE(r.converged);
      // Every node moved homogeneously; read the stretches off the far corner.
      const int corner = mesh.num_nodes() - 1;
      const double l1 = r.x[3 * corner + 2] / a, l2 = r.x[3 * corner] / a;
      EXPECT_NEAR(r.x[3 * corner + 1] / a, l2, 1e-9);
      // The analytic answer: l2(l1) from the free lateral faces, then l1 from the load.
      auto lateral_free = [&](double l1_) {
        return increasing_root(
            [&](double l2_) {
              double ax, lat;
              neo_hookean_uniaxial(m, lame, l1_, l2_, ax, lat);
              return lat;
            },
            0.5, 2.0);
      };
      const double want_l1 = increasing_root(
          [&](double l1_) {
            double ax, lat;
            neo_hookean_uniaxial(m, lame, l1_, lateral_free(l1_), ax, lat);
            return ax + T;
          },
          0.3, 1.0);
      EXPECT_NEAR(l1, want_l1, 1e-8) << material_name(m) << " T = " << T;
      EXPECT_NEAR(l2, lateral_free(want_l1), 1e-8) << material_name(m) << " T = " << T;
      EXPECT_LT(l1, 1 - 0.04 * T / 300);  // it did compress, by more under more load
    }
  }
}

// Tip deflection of a cantilever under a tip load P: Timoshenko's beam theory (nu = 0).
double timoshenko_tip(double P, double L, double h, double E) {
  const double I = h * h * h * h / 12, G = E / 2, A = h * h;
  return P * L * L * L / (3 * E * I) + P * L / (5.0 / 6.0 * G * A);
}

double cantilever_tip(Material m, const Vec3i& cells, double P, double& reaction_z) {
  const double L = 0.1, h = 0.01, E = 1e5;
  const TetMesh mesh = box_tet_mesh(Vec3::Zero(), Vec3(L, h, h), cells);
  const FemModel fem(mesh, m, lame_from_young(E, 0.0), "beam");
  StaticLoads loads;
  loads.fixed = nodes_where(mesh, [](const Vec3& X) { return X.x() < 1e-9; });
  for (int i : loads.fixed) loads.targets.push_back(mesh.nodes[i]);
  auto tip = [&](const Vec3& X) { return X.x() > L - 1e-9; };
  loads.force = traction_load(mesh, tip, Vec3(0, 0, -P));
  const StaticResult r = solve_static(fem, loads, fem.rest_positions(), {}, "cantilever");
  EXPECT_TRUE(r.converged);
  reaction_z = 0;
  for (const Vec3& f : r.reactions) reaction_z += f.z();
  double w = 0;
  const std::vector<int> tip_nodes = nodes_where(mesh, tip);
  for (int i : tip_nodes) w += r.x[3 * i + 2] - mesh.nodes[i].z();
  return -w / tip_nodes.size();
}

TEST(Statics, CantileverApproachesBeamTheoryAsTheMeshIsRefined) {
  const double L = 0.1, h = 0.01, E = 1e5;
  const double P =
      3 * E * (h * h * h * h / 12) * 1e-4 / (L * L * L);  // Euler-Bernoulli tip: 0.1 mm
  const double want = timoshenko_tip(P, L, h, E);
  double rz = 0;
  const double coarse = cantilever_tip(Material::Corotational, Vec3i(20, 2, 2), P, rz);
  const double fine = cantilever_tip(Material::Corotational, Vec3i(60, 6, 6), P, rz);
  // The holder takes the whole load.
  EXPECT_NEAR(rz, -P, 1e-6 * P);
  // Linear tets are too stiff in bending (they lock), less so when finer.
  EXPECT_LT(coarse, fine);
  EXPECT_LT(fine, want * 1.01);
  EXPECT_GT(fine, want * 0.85) << "fine " << fine << " want " << want;
  const double fine_nh = cantilever_tip(Material::NeoHookean, Vec3i(60, 6, 6), P, rz);
  EXPECT_NEAR(fine_nh, fine, 1e-3 * fine) << "the materials agree for small strains";
}

TEST(Statics, ProbeContactIsInEquilibriumWithTheHolders) {
  const double a = 0.02;
  const TetMesh mesh = box_tet_mesh(Vec3::Zero(), Vec3(a, a, a), Vec3i(6, 6, 6));
  const FemModel fem(mesh, Material::NeoHookean, lame_from_young(5e3, 0.45), "block");
  StaticLoads loads = held_at_the_bottom(mesh);
  for (const Face& f : mesh.boundary)
    for (int i : f) loads.contact_points.push_back(i);
  std::sort(loads.contact_points.begin(), loads.contact_points.end());
  loads.contact_points.erase(std::unique(loads.contact_points.begin(), loads.contact_points.end()),
                             loads.contact_points.end());
  const double r = 0.005, depth = 0.003;
  loads.spheres.push_back({Vec3(a / 2, a / 2, a + r), Vec3(a / 2, a / 2, a + r - depth), r});
  // The residual is the free gradient's norm; the sum of its entries (the forces' imbalance)
  // can be a few times larger, so the solve goes well below the 1e-6 checked.
  StaticOptions o;
  o.tolerance = 1e-8;
  const StaticResult res = solve_static(fem, loads, fem.rest_positions(), o, "probe");
  ASSERT_TRUE(res.converged);
  Vec3 held = Vec3::Zero();
  for (const Vec3& f : res.reactions) held += f;
  // The sphere presses down, the body pushes it back up, and the holders take it all.
  EXPECT_GT(res.contact_force.z(), 0);
  EXPECT_LT((held + res.contact_force).norm(), 1e-6 * res.contact_force.norm());
  EXPECT_LT(res.max_penetration, 0.02 * depth);
  const int top = nodes_where(mesh, [&](const Vec3& X) {
                    return (X - Vec3(a / 2, a / 2, a)).norm() < 1e-9;
                  }).front();
  // The point under the probe's centre slides a little on it (the mesh is not symmetric) but
  // stays on its surface, pushed down by about the depth.
  const double gap = (res.x.segment<3>(3 * top) - loads.spheres[0].center).norm() - r;
  EXPECT_LE(std::abs(gap), res.max_penetration + 1e-9);
  EXPECT_GT(a - res.x[3 * top + 2], 0.9 * depth);
}

// With the contact's full Hessian in the exact tangent (its part across the normal included),
// Newton converges quadratically once it is near; without it, each increment's last iterations
// crept down linearly (bench_fem's probe of a 10^3 box: 83 iterations without, 38 with).
TEST(Statics, APokeConvergesQuadraticallyNearTheSolution) {
  const double a = 0.06;
  const TetMesh mesh = box_tet_mesh(Vec3::Zero(), Vec3(a, a, a), Vec3i(8, 8, 8));
  const FemModel fem(mesh, Material::NeoHookean, lame_from_young(5e3, 0.45), "block");
  StaticLoads loads = held_at_the_bottom(mesh);
  for (const Face& f : mesh.boundary)
    if (mesh.nodes[f[0]].z() > a - 1e-9 && mesh.nodes[f[1]].z() > a - 1e-9 &&
        mesh.nodes[f[2]].z() > a - 1e-9)
      loads.contact_faces.push_back(f);
  const double r = 0.01;
  loads.spheres.push_back({Vec3(a / 2, a / 2, a + r), Vec3(a / 2, a / 2, a + r - 0.01), r});
  const StaticResult res = solve_static(fem, loads, fem.rest_positions(), {}, "probe");
  ASSERT_TRUE(res.converged);
  EXPECT_LT(res.iterations, 50) << "Newton iterations over the probe's four increments";
  EXPECT_GT(res.contact_force.z(), 0);
}

TEST(Statics, SpringModelsGoThroughTheSameSolver) {
  // One spring from a held point, pulled along itself (its end on rollers, so it cannot turn):
  // it stretches by F / k exactly.
  SpringModel m;
  m.rest_positions = Eigen::VectorXd::Zero(6);
  m.rest_positions[3] = 0.01;
  m.mass = Eigen::VectorXd::Constant(2, 1e-3);
  m.point_damping = Eigen::VectorXd::Zero(2);
  m.springs.push_back(make_spring({{1, 1.0}, {0, -1.0}}, Vec3::Zero(), SpringFamily::Structural,
                                  {200.0, 0.0}, m.rest_positions));
  StaticLoads loads;
  loads.fixed = {0};
  loads.targets = {Vec3::Zero()};
  loads.fixed_coords = {4, 5};
  loads.force = Eigen::VectorXd::Zero(6);
  loads.force[3] = 0.5;
  const StaticResult r = solve_static(SpringEnergy(m), loads, m.rest_positions, {}, "spring");
  ASSERT_TRUE(r.converged);
  EXPECT_NEAR(r.x[3], 0.01 + 0.5 / 200, 1e-12);
  EXPECT_NEAR(r.reactions[0].x(), 0.5, 1e-9);
  // A clustered model (spokes turned with their cluster) settles back to rest from a jittered
  // start: its forces are the gradient of its energy, rotations included.
  Eigen::VectorXd x;
  const SpringModel ball = test::clustered_ball(4, x);
  const StaticResult back = solve_static(SpringEnergy(ball), StaticLoads{}, x, {}, "ball");
  EXPECT_TRUE(back.converged);
  EXPECT_LT(elastic_energy(ball, back.x), 1e-12 * elastic_energy(ball, x));
}

// A spring model with its clusters' rotation coupling in the sparse Hessian, each cluster's points
// coupled densely (the route the solver took before the coupling became a low-rank part).
class DenseClusterCoupling final : public StaticEnergy {
 public:
  explicit DenseClusterCoupling(const SpringModel& model) : m_model(model), m_inner(model) {}
  int num_points() const override { return m_inner.num_points(); }
  double energy(const Eigen::VectorXd& x) const override { return m_inner.energy(x); }
  void gradient(const Eigen::VectorXd& x, Eigen::VectorXd& g) const override {
    m_inner.gradient(x, g);
  }
  Eigen::SparseMatrix<double> hessian(const Eigen::VectorXd& x, bool project) const override {
    return stiffness_matrix(m_model, x, project);
  }
  Eigen::SparseMatrix<double> low_rank(const Eigen::VectorXd& x, bool,
                                       Eigen::VectorXd& coef) const override {
    return m_inner.low_rank(x, true, coef);  // the volume term's part only
  }

 private:
  const SpringModel& m_model;
  SpringEnergy m_inner;
};

TEST(Statics, TheClustersCouplingAsALowRankPartGivesTheSameNewtonSteps) {
  Eigen::VectorXd x;
  const SpringModel ball = test::clustered_ball(7, x, 4e-3);
  const SpringEnergy energy(ball);
  // The sparse part plus the low-rank part is the exact Hessian, and the sparse part is sparser.
  Eigen::VectorXd coef;
  const Eigen::SparseMatrix<double> q = energy.low_rank(x, false, coef);
  ASSERT_EQ(q.cols(), 3 * ball.clusters);
  EXPECT_TRUE((coef.array() < 0).all());  // turning the cluster relieves its springs
  const Eigen::MatrixXd exact(stiffness_matrix(ball, x, false));
  const Eigen::MatrixXd split =
      Eigen::MatrixXd(energy.hessian(x, false)) +
      Eigen::MatrixXd(q) * coef.asDiagonal() * Eigen::MatrixXd(q).transpose();
  EXPECT_LT((split - exact).norm(), 1e-12 * exact.norm());
  EXPECT_LT(2 * energy.hessian(x, false).nonZeros(), stiffness_matrix(ball, x, false).nonZeros());
  // A pole pushed in: both routes take the same Newton steps to the same state.
  StaticLoads loads;
  loads.force = Eigen::VectorXd::Zero(x.size());
  loads.force.segment<3>(0) = -0.5 * ball.rest_positions.segment<3>(0).normalized();
  StaticOptions options;
  options.tolerance = 1e-10;
  const StaticResult a = solve_static(energy, loads, x, options, "low rank");
  const StaticResult b = solve_static(DenseClusterCoupling(ball), loads, x, options, "dense");
  ASSERT_TRUE(a.converged);
  ASSERT_TRUE(b.converged);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_LT((a.x - b.x).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT((a.x - ball.rest_positions).cwiseAbs().maxCoeff(), 1e-3);  // it moved
  // Newton near the solution: a few iterations per increment.
  EXPECT_LE(a.iterations, 6 * options.load_steps);
}

TEST(Statics, RefusesABodyThatIsNotHeld) {
  const TetMesh mesh = box_tet_mesh(Vec3::Zero(), Vec3(0.01, 0.01, 0.01), Vec3i(1, 1, 1));
  const FemModel fem(mesh, Material::NeoHookean, lame_from_young(5e3, 0.45), "cube");
  StaticLoads loads;
  loads.force = Eigen::VectorXd::Constant(3 * mesh.num_nodes(), 0.01);
  test::expect_input_error([&] { solve_static(fem, loads, fem.rest_positions(), {}, "free cube"); },
                           {"free cube", "not held"});
  loads.fixed = {0};  // one point: it can still turn about it
  loads.targets = {mesh.nodes[0]};
  test::expect_input_error(
      [&] { solve_static(fem, loads, fem.rest_positions(), {}, "pinned cube"); }, {"not held"});
  loads.fixed = {0, 1};  // two: about the line through them
  loads.targets = {mesh.nodes[0], mesh.nodes[1]};
  test::expect_input_error(
      [&] { solve_static(fem, loads, fem.rest_positions(), {}, "hinged cube"); }, {"not held"});
  loads.fixed = {0, 1, 2};
  loads.targets = {mesh.nodes[0], mesh.nodes[1], mesh.nodes[2]};
  EXPECT_TRUE(solve_static(fem, loads, fem.rest_positions(), {}, "held cube").converged);
  loads.targets.pop_back();
  test::expect_input_error([&] { solve_static(fem, loads, fem.rest_positions(), {}, "cube"); },
                           {"target"});
}

}  // namespace
}  // namespace medspring
