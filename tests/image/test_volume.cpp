#include <gtest/gtest.h>

#include "medspring/image/volume.hpp"

using namespace medspring;

namespace {

ImageGeometry oblique_grid() {
  ImageGeometry g;
  g.size = {10, 12, 7};
  g.spacing_mm = Vec3(0.8, 1.2, 2.5);
  g.origin_mm = Vec3(-30, 12, 100);
  // RAS-stored like clinical NIfTI, then a small rotation about z.
  const double a = 0.3;
  Mat3 rot;
  rot << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  g.direction = rot * Vec3(-1, -1, 1).asDiagonal();
  return g;
}

}  // namespace

TEST(Volume, IndexAndWorldRoundTrip) {
  const ImageGeometry g = oblique_grid();
  for (const Vec3& ijk : {Vec3(0, 0, 0), Vec3(3.5, 7.25, 1), Vec3(9, 11, 6)}) {
    const Vec3 lps = g.index_to_lps(ijk);
    EXPECT_LT((g.lps_to_index(lps) - ijk).norm(), 1e-9);
  }
  // One step along i moves spacing_x along the first direction column.
  const Vec3 step = g.index_to_lps(Vec3(1, 0, 0)) - g.index_to_lps(Vec3(0, 0, 0));
  EXPECT_NEAR(step.norm(), 0.8, 1e-12);
  EXPECT_LT((step / 0.8 - g.direction.col(0)).norm(), 1e-12);
}

TEST(Volume, RasAndLpsNegateXAndY) {
  const Vec3 ras(-78.1, 125.6, 357.4);
  EXPECT_EQ(ras_to_lps(ras), Vec3(78.1, -125.6, 357.4));
  EXPECT_EQ(lps_to_ras(ras_to_lps(ras)), ras);
}

TEST(Volume, ContainsIndexIncludesVoxelEdges) {
  const ImageGeometry g = oblique_grid();
  EXPECT_TRUE(g.contains_index(Vec3(-0.5, 0, 0)));
  EXPECT_TRUE(g.contains_index(Vec3(9.5, 11.5, 6.5)));
  EXPECT_FALSE(g.contains_index(Vec3(-0.51, 0, 0)));
  EXPECT_FALSE(g.contains_index(Vec3(0, 12, 0)));
}

TEST(Volume, TrilinearIsExactOnLinearFunctions) {
  ImageGeometry g;
  g.size = {6, 5, 4};
  ImageF f(g);
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 5; ++j)
      for (int i = 0; i < 6; ++i) f.at(i, j, k) = static_cast<float>(2 * i - 3 * j + 0.5 * k + 7);
  for (const Vec3& p : {Vec3(0.3, 1.7, 2.2), Vec3(4.9, 0.1, 0.5), Vec3(2, 2, 2)})
    EXPECT_NEAR(sample_trilinear(f, p), 2 * p.x() - 3 * p.y() + 0.5 * p.z() + 7, 1e-4);
  // Beyond the grid the value clamps to the edge.
  EXPECT_NEAR(sample_trilinear(f, Vec3(-3, 0, 0)), f.at(0, 0, 0), 1e-5);
}

TEST(Volume, SameGridComparesEverything) {
  ImageGeometry a = oblique_grid(), b = a;
  EXPECT_TRUE(a.same_grid(b));
  b.origin_mm.x() += 0.01;
  EXPECT_FALSE(a.same_grid(b));
  b = a;
  b.size[2] = 8;
  EXPECT_FALSE(a.same_grid(b));
}
