// A surface kept from passing through itself: two blocks of one mesh pressed together stop at
// each other and share the load; the barrier's gradient against finite differences; a surface
// at rest is not pressed, however narrow its gaps; a state whose surface crosses itself is told.

#include <gtest/gtest.h>

#include <random>

#include "medspring/fem/fem_model.hpp"
#include "medspring/mesh/self_intersection.hpp"

namespace medspring {
namespace {

// Two cubes of side a, one above the other with a gap between them, as one mesh.
TetMesh two_blocks(double a, double gap, int cells) {
  const TetMesh lower = box_tet_mesh(Vec3::Zero(), Vec3(a, a, a), Vec3i::Constant(cells));
  const TetMesh upper = box_tet_mesh(Vec3(0.2 * a, 0.1 * a, a + gap),
                                     Vec3(1.2 * a, 1.1 * a, 2 * a + gap), Vec3i::Constant(cells));
  TetMesh m = lower;
  const int offset = lower.num_nodes();
  m.nodes.insert(m.nodes.end(), upper.nodes.begin(), upper.nodes.end());
  for (Tet t : upper.tets) {
    for (int& v : t) v += offset;
    m.tets.push_back(t);
  }
  m.boundary = boundary_faces(m.tets, m.num_nodes());
  return m;
}

int crossings(const TetMesh& mesh, const Eigen::VectorXd& x) {
  TriMesh t;
  for (int i = 0; i < mesh.num_nodes(); ++i) t.vertices.push_back(x.segment<3>(3 * i));
  t.faces = mesh.boundary;
  return count_self_intersections(t);
}

TEST(SelfContact, BlocksPressedTogetherStopAtEachOtherAndShareTheLoad) {
  // The lower block held at its bottom; the upper one on soft springs to where it is, pushed
  // down by a force that would take it twice the gap down on its springs alone.
  const double a = 0.01, gap = 0.002, push = 2 * gap;
  const TetMesh mesh = two_blocks(a, gap, 4);
  const FemModel fem(mesh, Material::NeoHookean, lame_from_young(5e3, 0.45), "blocks");
  std::vector<int> upper;
  std::vector<double> k;
  std::vector<Vec3> anchors;
  StaticLoads loads;
  loads.force = Eigen::VectorXd::Zero(3 * mesh.num_nodes());
  std::vector<int> top;
  for (int i = 0; i < mesh.num_nodes(); ++i) {
    const Vec3& X = mesh.nodes[i];
    if (X.z() < 1e-9) {
      loads.fixed.push_back(i);
      loads.targets.push_back(X);
    }
    if (X.z() > a + gap / 2) {
      upper.push_back(i);
      k.push_back(0.5);  // N/m each: far softer than the block
      anchors.push_back(X);
    }
    if (X.z() > 2 * a + gap - 1e-9) top.push_back(i);
  }
  const double force = 0.5 * upper.size() * push;
  for (int i : top) loads.force[3 * i + 2] = -force / top.size();
  const AnchoredEnergy energy(fem, upper, k, anchors);
  // Without self-contact the upper block would sink into the lower one.
  Eigen::VectorXd through = fem.rest_positions();
  for (int i : upper) through[3 * i + 2] -= push;
  EXPECT_GT(crossings(mesh, through), 0);
  loads.self_contact.faces = mesh.boundary;
  const StaticResult r = solve_static(energy, loads, fem.rest_positions(), {}, "blocks");
  ASSERT_TRUE(r.converged);
  EXPECT_EQ(crossings(mesh, r.x), 0);
  EXPECT_GT(r.self_contacts, 0);
  // The upper block rests on the lower one (where it is over it), within the skin; the lower
  // block's holder takes what the upper one's springs do not, through the contact.
  double lowest = 1e300, highest = -1e300;
  for (int i = 0; i < mesh.num_nodes(); ++i) {
    if (std::abs(mesh.nodes[i].z() - (a + gap)) < 1e-9 && mesh.nodes[i].x() < a - 1e-9 &&
        mesh.nodes[i].y() < a - 1e-9)
      lowest = std::min(lowest, r.x[3 * i + 2]);
    if (std::abs(mesh.nodes[i].z() - a) < 1e-9 && mesh.nodes[i].x() > 0.2 * a - 1e-9 &&
        mesh.nodes[i].y() > 0.1 * a - 1e-9)
      highest = std::max(highest, r.x[3 * i + 2]);
  }
  EXPECT_GT(lowest - highest, -0.05 * gap);
  Vec3 held = Vec3::Zero();
  for (const Vec3& f : r.reactions) held += f;
  double springs = 0;
  for (size_t j = 0; j < upper.size(); ++j)
    springs += k[j] * (r.x[3 * upper[j] + 2] - anchors[j].z());
  EXPECT_GT(-held.z(), 0.1 * force) << "the contact carries a share";
  EXPECT_NEAR(held.z() + springs, -force, 1e-6 * force) << "the body is in equilibrium";
}

TEST(SelfContact, GradientMatchesFiniteDifferencesAndNothingIsPressedAtRest) {
  const double a = 0.01, gap = 0.002;
  const TetMesh mesh = two_blocks(a, gap, 2);
  const FemModel fem(mesh, Material::NeoHookean, lame_from_young(5e3, 0.45), "blocks");
  const Eigen::VectorXd rest = fem.rest_positions();
  SelfContact contact({mesh.boundary}, rest, 100.0);
  EXPECT_GT(contact.skin(), 0);
  EXPECT_LE(contact.skin(), 0.5 * gap);
  contact.find_pairs(rest);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(rest.size());
  EXPECT_EQ(contact.add(rest, g, nullptr, nullptr), 0);
  EXPECT_EQ(contact.energy(rest), 0);
  // The upper block lowered into the lower one's skin and a little beyond, unevenly.
  Eigen::VectorXd x = rest;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-2e-4, 2e-4);
  for (int i = 0; i < mesh.num_nodes(); ++i) {
    if (mesh.nodes[i].z() > a + 1e-9) x[3 * i + 2] -= gap - 0.5 * contact.skin();
    for (int k = 0; k < 3; ++k) x[3 * i + k] += 1e-3 * u(rng);
  }
  contact.find_pairs(x);
  g.setZero();
  ASSERT_GT(contact.add(x, g, nullptr, nullptr), 0);
  const double step = 1e-9;
  for (int c = 0; c < x.size(); ++c) {
    Eigen::VectorXd xp = x, xm = x;
    xp[c] += step;
    xm[c] -= step;
    EXPECT_NEAR(g[c], (contact.energy(xp) - contact.energy(xm)) / (2 * step), 1e-5 * g.norm())
        << "coordinate " << c;
  }
}

TEST(SelfContact, TellsAStateWhoseSurfaceCrossesItself) {
  // The line search refuses a step after which two triangles cross (a long step can jump the
  // skin): crosses() is that check, the same as counting the surface's intersections.
  const double a = 0.01, gap = 0.002;
  const TetMesh mesh = two_blocks(a, gap, 2);
  const FemModel fem(mesh, Material::NeoHookean, lame_from_young(5e3, 0.45), "blocks");
  const Eigen::VectorXd rest = fem.rest_positions();
  const SelfContact contact({mesh.boundary}, rest, 100.0);
  EXPECT_FALSE(contact.crosses(rest));
  Eigen::VectorXd sunk = rest;
  for (int i = 0; i < mesh.num_nodes(); ++i)
    if (mesh.nodes[i].z() > a + 1e-9) sunk[3 * i + 2] -= gap + 0.3 * a;  // a third into it
  ASSERT_GT(crossings(mesh, sunk), 0);
  EXPECT_TRUE(contact.crosses(sunk));
}

}  // namespace
}  // namespace medspring
