#include <gtest/gtest.h>

#include <random>

#include "medspring/image/filters.hpp"

using namespace medspring;

namespace {

ImageF ramp(const ImageGeometry& g, const Vec3& slope_per_mm) {
  ImageF f(g);
  for (int k = 0; k < g.size[2]; ++k)
    for (int j = 0; j < g.size[1]; ++j)
      for (int i = 0; i < g.size[0]; ++i)
        f.at(i, j, k) = static_cast<float>(slope_per_mm.dot(g.index_to_lps(Vec3(i, j, k))));
  return f;
}

ImageGeometry grid() {
  ImageGeometry g;
  g.size = {20, 18, 12};
  g.spacing_mm = Vec3(1.0, 1.5, 3.0);
  g.direction = Vec3(-1, -1, 1).asDiagonal();
  g.origin_mm = Vec3(10, -5, 2);
  return g;
}

}  // namespace

TEST(Filters, SmoothingKeepsConstantsAndLinearInteriors) {
  ImageF c(grid(), 42.f);
  for (float v : gaussian_smooth(c, 2.0).data) ASSERT_NEAR(v, 42.f, 1e-3);
  // A symmetric kernel leaves a linear ramp unchanged away from the borders.
  const ImageF r = ramp(grid(), Vec3(0.5, -1.0, 2.0));
  const ImageF s = gaussian_smooth(r, 1.5);
  for (int k = 3; k < 9; ++k)
    for (int j = 6; j < 12; ++j)
      for (int i = 6; i < 14; ++i) ASSERT_NEAR(s.at(i, j, k), r.at(i, j, k), 1e-2);
}

TEST(Filters, SmoothingReducesNoiseByTheExpectedFactor) {
  ImageGeometry g;
  g.size = {40, 40, 40};
  ImageF n(g);
  std::mt19937 rng(5);
  std::normal_distribution<float> noise(0, 10);
  for (float& v : n.data) v = noise(rng);
  const ImageF s = gaussian_smooth(n, 1.0);
  double sq = 0;
  int count = 0;
  for (int k = 5; k < 35; ++k)
    for (int j = 5; j < 35; ++j)
      for (int i = 5; i < 35; ++i, ++count) sq += s.at(i, j, k) * s.at(i, j, k);
  // White noise through a unit-sigma Gaussian: sd falls by (2 sqrt(pi))^(3/2) = 6.6.
  EXPECT_NEAR(std::sqrt(sq / count), 10.0 / 6.6, 0.15);
}

TEST(Filters, GradientOfARampIsItsSlopeInWorldUnits) {
  const Vec3 slope(0.5, -1.0, 2.0);
  const ImageF r = ramp(grid(), slope);
  const ImageF gm = gradient_magnitude(r);
  EXPECT_NEAR(gm.at(10, 9, 6), slope.norm(), 1e-3);
  const Vec3 g = sample_gradient(r, Vec3(10.3, 8.6, 5.5));
  EXPECT_LT((g - slope).norm(), 1e-3);
}

TEST(Filters, BoxSmoothingMatchesFullSmoothingInsideTheBox) {
  ImageF n(grid());
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(-50, 50);
  for (float& v : n.data) v = u(rng);
  const ImageF full = gaussian_smooth(n, 2.0);
  const ImageF box = gaussian_smooth_box(n, 2.0, Vec3i(5, 4, 3), Vec3i(14, 12, 8));
  for (int k = 3; k <= 8; ++k)
    for (int j = 4; j <= 12; ++j)
      for (int i = 5; i <= 14; ++i) ASSERT_NEAR(box.at(i, j, k), full.at(i, j, k), 1e-3);
  EXPECT_EQ(box.at(0, 0, 0), n.at(0, 0, 0));  // outside the box: untouched
}
