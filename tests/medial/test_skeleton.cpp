// Skeletons of shapes whose medial structure is known.
#include <gtest/gtest.h>

#include <cmath>

#include "medial/shapes.hpp"
#include "medspring/core/error.hpp"
#include "medspring/medial/skeleton.hpp"

using namespace medspring;
using medspring::test::segment_distance;
using medspring::test::shape_mask;

namespace {

// The longest branch's end-to-end direction and extent.
const SkeletonBranch& longest(const SkeletonGraph& g) {
  return *std::max_element(
      g.branches.begin(), g.branches.end(),
      [](const SkeletonBranch& a, const SkeletonBranch& b) { return a.length() < b.length(); });
}

}  // namespace

TEST(Skeleton, EllipsoidGivesOneBranchAlongItsMajorAxis) {
  const Vec3 axes(30, 15, 11);  // mm
  const Mask m =
      shape_mask(Vec3(-35, -20, -16), Vec3(35, 20, 16), Vec3(1, 1, 1),
                 [&](const Vec3& p) { return p.cwiseQuotient(axes).squaredNorm() <= 1.0; });
  const SkeletonGraph g = extract_skeleton(m);
  ASSERT_EQ(g.branches.size(), 1u);
  const SkeletonBranch& b = g.branches[0];
  const Vec3 dir = (b.points.back() - b.points.front()).normalized();
  EXPECT_GT(std::abs(dir.x()), std::cos(5.0 * M_PI / 180.0)) << dir.transpose();
  double lo = 1e9, hi = -1e9;
  for (const Vec3& p : b.points) {
    lo = std::min(lo, p.x());
    hi = std::max(hi, p.x());
  }
  EXPECT_GE(hi - lo, 0.7 * 2 * axes.x());
}

TEST(Skeleton, BentTubeStaysOnItsCentreLine) {
  // A quarter torus: centre line of radius 40 mm in the xy plane, tube radius 6 mm.
  const double R = 40, r = 6;
  auto centre_distance = [&](const Vec3& p) {
    const double ang = std::atan2(p.y(), p.x());
    const double a = std::clamp(ang, 0.0, M_PI / 2);
    const Vec3 c(R * std::cos(a), R * std::sin(a), 0);
    return (p - c).norm();
  };
  const Mask m = shape_mask(Vec3(-8, -8, -8), Vec3(48, 48, 8), Vec3(1, 1, 1),
                            [&](const Vec3& p) { return centre_distance(p) <= r; });
  const SkeletonGraph g = extract_skeleton(m);
  ASSERT_EQ(g.branches.size(), 1u);
  for (const Vec3& p : g.branches[0].points) {
    const double ang = std::atan2(p.y(), p.x());
    if (ang < 0 || ang > M_PI / 2) continue;  // the rounded ends beyond the quarter
    EXPECT_LT(std::abs(std::hypot(p.x(), p.y()) - R) + std::abs(p.z()), 1.0 + 1e-9)
        << p.transpose();
  }
  EXPECT_GT(longest(g).length(), 0.8 * R * M_PI / 2);
}

TEST(Skeleton, YShapedTubeGivesThreeBranchesAtOneJunction) {
  const Vec3 j(0, 0, 0), a(0, -40, 0), b(30, 30, 0), c(-30, 30, 0);
  const double r = 6;
  const Mask m = shape_mask(Vec3(-40, -48, -8), Vec3(40, 40, 8), Vec3(1, 1, 1), [&](const Vec3& p) {
    return segment_distance(p, j, a) <= r || segment_distance(p, j, b) <= r ||
           segment_distance(p, j, c) <= r;
  });
  const SkeletonGraph g = extract_skeleton(m);
  EXPECT_EQ(g.branches.size(), 3u);
  const auto deg = g.degrees();
  EXPECT_EQ(std::count(deg.begin(), deg.end(), 3), 1);
  EXPECT_EQ(std::count(deg.begin(), deg.end(), 1), 3);
  for (size_t n = 0; n < g.nodes.size(); ++n) {
    if (deg[n] == 3) {
      EXPECT_LT(g.nodes[n].norm(), 4.0);  // the junction sits where the arms meet
    }
  }
}

TEST(Skeleton, SphereWithABumpGainsNoSpur) {
  const double R = 20;
  const Vec3 bump(R, 0, 0);
  const Mask plain = shape_mask(Vec3(-25, -25, -25), Vec3(28, 25, 25), Vec3(1, 1, 1),
                                [&](const Vec3& p) { return p.norm() <= R; });
  const Mask bumped =
      shape_mask(Vec3(-25, -25, -25), Vec3(28, 25, 25), Vec3(1, 1, 1),
                 [&](const Vec3& p) { return p.norm() <= R || (p - bump).norm() <= 4; });
  const SkeletonGraph a = extract_skeleton(plain), b = extract_skeleton(bumped);
  EXPECT_LE(b.branches.size(), a.branches.size());
  EXPECT_LT(b.total_length(), a.total_length() + 3.0);
}

TEST(Skeleton, AnisotropicVoxelsGiveTheSameSkeleton) {
  const Vec3 axes(30, 12, 10);
  auto inside = [&](const Vec3& p) { return p.cwiseQuotient(axes).squaredNorm() <= 1.0; };
  const SkeletonGraph iso =
      extract_skeleton(shape_mask(Vec3(-35, -16, -14), Vec3(35, 16, 14), Vec3(1, 1, 1), inside));
  const SkeletonGraph aniso =
      extract_skeleton(shape_mask(Vec3(-35, -16, -14), Vec3(35, 16, 14), Vec3(1, 1, 3), inside));
  ASSERT_EQ(aniso.branches.size(), 1u);
  EXPECT_NEAR(aniso.total_length(), iso.total_length(), 0.15 * iso.total_length());
}

TEST(Skeleton, EmptyMaskIsAnInputError) {
  ImageGeometry g;
  g.size = {8, 8, 8};
  EXPECT_THROW(extract_skeleton(Mask(g, 0)), InputError);
}
