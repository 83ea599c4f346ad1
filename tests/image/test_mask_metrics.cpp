#include <gtest/gtest.h>

#include "medspring/core/error.hpp"
#include "medspring/image/mask_metrics.hpp"
#include "medspring/image/mask_ops.hpp"

using namespace medspring;

namespace {

Mask ball(const ImageGeometry& g, const Vec3& c, double r) {
  Mask m(g, 0);
  for (int k = 0; k < g.size[2]; ++k)
    for (int j = 0; j < g.size[1]; ++j)
      for (int i = 0; i < g.size[0]; ++i)
        m.at(i, j, k) = (g.index_to_lps(Vec3(i, j, k)) - c).norm() <= r;
  return m;
}

ImageGeometry grid() {
  ImageGeometry g;
  g.size = {48, 48, 48};
  g.spacing_mm = Vec3(1, 1, 1);
  return g;
}

}  // namespace

TEST(MaskMetrics, IdenticalMasksArePerfect) {
  const Mask a = ball(grid(), Vec3(24, 24, 24), 10);
  const MaskComparison c = compare_masks(a, a);
  EXPECT_DOUBLE_EQ(c.dice, 1.0);
  EXPECT_DOUBLE_EQ(c.mean_surface_distance_mm, 0.0);
  EXPECT_DOUBLE_EQ(c.hausdorff95_mm, 0.0);
}

TEST(MaskMetrics, ConcentricBallsAreTheirRadiiApart) {
  const Mask a = ball(grid(), Vec3(24, 24, 24), 14), b = ball(grid(), Vec3(24, 24, 24), 10);
  const MaskComparison c = compare_masks(a, b);
  EXPECT_NEAR(c.mean_surface_distance_mm, 4.0, 0.6);
  EXPECT_NEAR(c.hausdorff95_mm, 4.0, 1.0);
  const double expected_dice = 2.0 * std::pow(10.0, 3) / (std::pow(10.0, 3) + std::pow(14.0, 3));
  EXPECT_NEAR(c.dice, expected_dice, 0.02);
  EXPECT_GT(c.volume_a_ml, c.volume_b_ml);
}

TEST(MaskMetrics, ShiftedBallHasKnownOverlap) {
  const Mask a = ball(grid(), Vec3(24, 24, 24), 10), b = ball(grid(), Vec3(26, 24, 24), 10);
  const MaskComparison c = compare_masks(a, b);
  // Two balls of radius R whose centres are d apart overlap by (1 - 3d/4R + d^3/16R^3).
  const double d = 2, R = 10;
  EXPECT_NEAR(c.dice, 1 - 3 * d / (4 * R) + d * d * d / (16 * R * R * R), 0.02);
  EXPECT_NEAR(c.hausdorff_mm, 2.0, 0.5);
}

TEST(MaskMetrics, DifferentGridsAreRefused) {
  ImageGeometry g2 = grid();
  g2.spacing_mm = Vec3(2, 2, 2);
  EXPECT_THROW(compare_masks(ball(grid(), Vec3(24, 24, 24), 8), ball(g2, Vec3(24, 24, 24), 8)),
               InputError);
}

TEST(MaskOps, ComponentsBoundariesAndDeepestVoxel) {
  Mask m(grid(), 0);
  const Mask a = ball(grid(), Vec3(12, 12, 12), 6), b = ball(grid(), Vec3(34, 34, 34), 4);
  for (size_t i = 0; i < m.data.size(); ++i) m.data[i] = a.data[i] | b.data[i];
  std::vector<int> labels;
  std::vector<std::size_t> sizes;
  ASSERT_EQ(label_components(m, labels, sizes), 2);
  EXPECT_GT(sizes[0], sizes[1]);  // ordered by size
  EXPECT_EQ(count_set(largest_component(m)), count_set(a));
  double depth = 0;
  const Vec3i deep = deepest_voxel(a, &depth);
  EXPECT_LE((deep - Vec3i(12, 12, 12)).cast<double>().norm(), 1.0);
  EXPECT_NEAR(depth, 7.0,
              1.0);  // radius 6 ball: 6 voxels to the last inside one, 7 to the first outside
  const Mask s = boundary_voxels(a);
  EXPECT_LT(count_set(s), count_set(a));
  EXPECT_GT(count_set(s), 0u);
  EXPECT_FALSE(touches_border(m));
  Mask edge(grid(), 0);
  edge.at(0, 5, 5) = 1;
  EXPECT_TRUE(touches_border(edge));
}

TEST(MaskOps, SelectLabelAndLabelIds) {
  ImageGeometry g;
  g.size = {4, 4, 4};
  ImageF labels(g, 0.f);
  labels.at(1, 1, 1) = 3;
  labels.at(2, 2, 2) = 3.0000001f;
  labels.at(3, 3, 3) = 5;
  EXPECT_EQ(count_set(select_label(labels, 3)), 2u);
  EXPECT_EQ(label_ids(labels), (std::vector<int>{3, 5}));
}
