// The static solver on spring models with a volume term: a ball squeezed between its poles,
// or pressed by a rigid sphere, keeps its volume when the term is stiff and loses it clearly
// without; and Newton, with the term's dense rank-one part added by Sherman-Morrison,
// converges in about as few iterations as without the term.

#include <gtest/gtest.h>

#include <cmath>

#include "medspring/fem/statics.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/model/spring_forces.hpp"
#include "medspring/model/surface_model.hpp"

namespace medspring {
namespace {

constexpr double kStiffBulk = 1e5;  // Pa: nearly incompressible next to the springs

// An icosphere surface model of radius 30 mm about the origin (return springs included),
// with a volume term of bulk modulus `modulus` (0: none).
SpringModel ball(double modulus, bool return_springs = true, int level = 2) {
  SpringModel m = build_surface_model(make_icosphere(level, 30.0));
  if (!return_springs) {
    std::vector<Spring> kept;
    for (const Spring& s : m.springs)
      if (s.family != SpringFamily::Return) kept.push_back(s);
    m.springs = kept;
  }
  set_volume_modulus(m, modulus);
  return m;
}

Vec3 point(const Eigen::VectorXd& x, int i) {
  return x.segment<3>(3 * i);
}

// The topmost point and the one opposite it.
void poles(const SpringModel& m, int& top, int& bottom) {
  top = 0;
  for (int i = 1; i < m.num_points(); ++i)
    if (m.rest_positions[3 * i + 2] > m.rest_positions[3 * top + 2]) top = i;
  bottom = 0;
  for (int i = 1; i < m.num_points(); ++i)
    if ((point(m.rest_positions, i) + point(m.rest_positions, top)).norm() <
        (point(m.rest_positions, bottom) + point(m.rest_positions, top)).norm())
      bottom = i;
}

// Forces of `size` newtons on the two poles, toward each other.
StaticLoads pole_squeeze(const SpringModel& m, double size) {
  int top, bottom;
  poles(m, top, bottom);
  const Vec3 axis = (point(m.rest_positions, top) - point(m.rest_positions, bottom)).normalized();
  StaticLoads loads;
  loads.force = Eigen::VectorXd::Zero(m.rest_positions.size());
  loads.force.segment<3>(3 * top) = -size * axis;
  loads.force.segment<3>(3 * bottom) = size * axis;
  return loads;
}

// |elastic forces + external forces| over the free coordinates, relative to the external ones.
double equilibrium_error(const SpringModel& m, const StaticLoads& loads, const Eigen::VectorXd& x) {
  Eigen::VectorXd f = Eigen::VectorXd::Zero(x.size());
  add_elastic_forces(m, x, f);
  if (loads.force.size()) f += loads.force;
  for (int i : loads.fixed) f.segment<3>(3 * i).setZero();
  return f.norm() / (loads.force.size() ? loads.force.norm() : 1.0);
}

// Mean distance from the axis of the points near the equator (|z| below a fifth of the radius).
double equator_radius(const SpringModel& m, const Eigen::VectorXd& x) {
  double sum = 0;
  int count = 0;
  for (int i = 0; i < m.num_points(); ++i)
    if (std::abs(m.rest_positions[3 * i + 2]) < 0.006) {
      sum += std::hypot(x[3 * i], x[3 * i + 1]);
      ++count;
    }
  return sum / count;
}

// The same energy without its rank-one part: Newton then works with a tangent that misses the
// volume term's dense stiffness.
class WithoutRankOne final : public StaticEnergy {
 public:
  explicit WithoutRankOne(const StaticEnergy& inner) : m_inner(inner) {}
  int num_points() const override { return m_inner.num_points(); }
  double energy(const Eigen::VectorXd& x) const override { return m_inner.energy(x); }
  void gradient(const Eigen::VectorXd& x, Eigen::VectorXd& g) const override {
    m_inner.gradient(x, g);
  }
  Eigen::SparseMatrix<double> hessian(const Eigen::VectorXd& x, bool project) const override {
    return m_inner.hessian(x, project);
  }

 private:
  const StaticEnergy& m_inner;
};

TEST(StaticsVolume, SqueezedBallKeepsItsVolumeWithAStiffVolumeTerm) {
  const double F = 0.3;  // N on each pole: they come 35-40% closer
  const SpringModel soft = ball(0), stiff = ball(kStiffBulk);
  const StaticLoads loads = pole_squeeze(soft, F);
  const double v0 = stiff.rest_volume;
  ASSERT_GT(v0, 0);
  const StaticResult without =
      solve_static(SpringEnergy(soft), loads, soft.rest_positions, {}, "squeeze");
  const StaticResult with =
      solve_static(SpringEnergy(stiff), loads, stiff.rest_positions, {}, "squeeze, volume");
  ASSERT_TRUE(without.converged);
  ASSERT_TRUE(with.converged);
  EXPECT_LE(without.residual, StaticOptions{}.tolerance);
  EXPECT_LE(with.residual, StaticOptions{}.tolerance);
  // Equilibrium, checked from the model's own forces.
  EXPECT_LT(equilibrium_error(soft, loads, without.x), 1e-5);
  EXPECT_LT(equilibrium_error(stiff, loads, with.x), 1e-5);
  const double v_without = enclosed_volume(soft, without.x) / v0,
               v_with = enclosed_volume(stiff, with.x) / v0;
  int top, bottom;
  poles(soft, top, bottom);
  const double gap0 = (point(soft.rest_positions, top) - point(soft.rest_positions, bottom)).norm();
  const double gap_without = (point(without.x, top) - point(without.x, bottom)).norm() / gap0;
  const double gap_with = (point(with.x, top) - point(with.x, bottom)).norm() / gap0;
  // Both squeezed clearly; only the one without the term loses its volume.
  EXPECT_LT(gap_without, 0.8);
  EXPECT_LT(gap_with, 0.9);
  EXPECT_LT(v_without, 0.95);
  EXPECT_LT(std::abs(v_with - 1), 0.005);
  EXPECT_LT(v_with, 1.0) << "squeezed: a little less, never more";
  // The volume goes somewhere: the ball bulges out at its equator.
  EXPECT_GT(equator_radius(stiff, with.x), equator_radius(soft, without.x));
  EXPECT_GT(equator_radius(stiff, with.x), equator_radius(stiff, stiff.rest_positions));
}

TEST(StaticsVolume, NewtonWithTheRankOnePartConvergesInFewIterations) {
  // A small load: the springs' exact tangent stays positive definite all the way (larger
  // ones dimple the poles, through states where only the projected tangent factors, and every
  // model then converges linearly for a while).
  const double F = 0.05;
  const SpringModel soft = ball(0), stiff = ball(kStiffBulk), stiffer = ball(10 * kStiffBulk);
  const StaticLoads loads = pole_squeeze(soft, F);
  StaticOptions options;
  options.tolerance = 1e-10;
  const StaticResult r0 =
      solve_static(SpringEnergy(soft), loads, soft.rest_positions, options, "squeeze");
  const StaticResult r1 =
      solve_static(SpringEnergy(stiff), loads, stiff.rest_positions, options, "squeeze, volume");
  const StaticResult r2 = solve_static(SpringEnergy(stiffer), loads, stiffer.rest_positions,
                                       options, "squeeze, stiffer");
  ASSERT_TRUE(r0.converged);
  ASSERT_TRUE(r1.converged);
  ASSERT_TRUE(r2.converged);
  // A stiff term (ten times, a hundred times the springs) costs few iterations more.
  EXPECT_LE(r1.iterations, r0.iterations + 2 * options.load_steps);
  EXPECT_LE(r2.iterations, r0.iterations + 2 * options.load_steps);
  EXPECT_LE(r2.iterations, 8 * options.load_steps);
  // Quadratic near the solution: six more digits cost at most a couple more iterations per
  // increment.
  StaticOptions loose;
  loose.tolerance = 1e-4;
  const StaticResult l1 =
      solve_static(SpringEnergy(stiff), loads, stiff.rest_positions, loose, "squeeze, loose");
  ASSERT_TRUE(l1.converged);
  EXPECT_LE(r1.iterations - l1.iterations, 2 * options.load_steps);
  // Without the rank-one part the tangent misses the term's dense stiffness, and Newton
  // crawls (or stops): the part is what makes it fast.
  options.max_total_iterations = 100;
  const SpringEnergy e1(stiff);
  const StaticResult hidden = solve_static(WithoutRankOne(e1), loads, stiff.rest_positions, options,
                                           "squeeze, no rank one");
  EXPECT_TRUE(!hidden.converged || hidden.iterations > 3 * r1.iterations)
      << hidden.iterations << " vs " << r1.iterations;
  // Where both converge, they agree.
  if (hidden.converged) {
    EXPECT_LT((hidden.x - r1.x).cwiseAbs().maxCoeff(), 1e-6);
  }
}

TEST(StaticsVolume, AnchoredEnergyForwardsTheRankOnePart) {
  // The return springs as an elastic foundation around a model without them: the same problem,
  // the same answer, as fast.
  const double F = 0.3;
  const SpringModel full = ball(kStiffBulk), shell = ball(kStiffBulk, false);
  ASSERT_LT(shell.springs.size(), full.springs.size());
  std::vector<int> points;
  std::vector<double> k;
  std::vector<Vec3> anchors;
  for (const Spring& s : full.springs)
    if (s.family == SpringFamily::Return) {
      points.push_back(s.points[0]);
      k.push_back(s.stiffness);
      anchors.push_back(-s.offset);
    }
  ASSERT_EQ(static_cast<int>(points.size()), full.num_points());
  const SpringEnergy inner(shell);
  const AnchoredEnergy anchored(inner, points, k, anchors);
  Eigen::VectorXd x = full.rest_positions * 0.97, coef, w;
  const Eigen::MatrixXd u(anchored.low_rank(x, true, coef));
  ASSERT_EQ(coef.size(), 1);
  EXPECT_EQ(coef[0], volume_rank_one(shell, x, w));
  EXPECT_EQ(Eigen::VectorXd(u.col(0)), w);
  EXPECT_GT(w.norm(), 0);
  const StaticLoads loads = pole_squeeze(full, F);
  const StaticResult a = solve_static(anchored, loads, full.rest_positions, {}, "anchored");
  const StaticResult b =
      solve_static(SpringEnergy(full), loads, full.rest_positions, {}, "return springs");
  ASSERT_TRUE(a.converged);
  ASSERT_TRUE(b.converged);
  EXPECT_LT((a.x - b.x).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_LE(a.iterations, b.iterations + 2);
  EXPECT_LT(std::abs(enclosed_volume(shell, a.x) / shell.rest_volume - 1), 0.005);
}

TEST(StaticsVolume, BallPressedByASphereKeepsItsVolume) {
  // Held at its bottom cap, pressed from above by a rigid sphere 15 mm deep (of its 60).
  const double r = 0.02, depth = 0.015;
  auto press = [&](const SpringModel& m) {
    StaticLoads loads;
    double zmin = 1, zmax = -1;
    for (int i = 0; i < m.num_points(); ++i) {
      zmin = std::min(zmin, m.rest_positions[3 * i + 2]);
      zmax = std::max(zmax, m.rest_positions[3 * i + 2]);
    }
    for (int i = 0; i < m.num_points(); ++i)
      if (m.rest_positions[3 * i + 2] < zmin + 0.005) {
        loads.fixed.push_back(i);
        loads.targets.push_back(point(m.rest_positions, i));
      }
    loads.contact_faces = m.surface_faces;
    loads.spheres.push_back({Vec3(0, 0, zmax + r), Vec3(0, 0, zmax + r - depth), r});
    return loads;
  };
  const SpringModel soft = ball(0, false), stiff = ball(kStiffBulk, false);
  const StaticLoads loads = press(soft);
  ASSERT_GE(loads.fixed.size(), 3u);
  const StaticResult without =
      solve_static(SpringEnergy(soft), loads, soft.rest_positions, {}, "press");
  const StaticResult with =
      solve_static(SpringEnergy(stiff), loads, stiff.rest_positions, {}, "press, volume");
  ASSERT_TRUE(without.converged);
  ASSERT_TRUE(with.converged);
  EXPECT_LE(with.residual, StaticOptions{}.tolerance);
  const double v_without = enclosed_volume(soft, without.x) / stiff.rest_volume;
  const double v_with = enclosed_volume(stiff, with.x) / stiff.rest_volume;
  EXPECT_LT(v_without, 0.96);
  EXPECT_LT(std::abs(v_with - 1), 0.005);
  // The sphere is pushed back up, harder by the pressurised ball; the holders take it all.
  EXPECT_GT(without.contact_force.z(), 0);
  EXPECT_GT(with.contact_force.z(), 1.5 * without.contact_force.z());
  Vec3 held = Vec3::Zero();
  for (const Vec3& f : with.reactions) held += f;
  EXPECT_LT((held + with.contact_force).norm(), 1e-5 * with.contact_force.norm());
  EXPECT_LT(with.max_penetration, 0.05 * depth);
}

}  // namespace
}  // namespace medspring
