#include <gtest/gtest.h>

#include <random>

#include "medspring/image/distance_transform.hpp"

using namespace medspring;

namespace {

// Brute force: distance from each voxel centre to the nearest set voxel centre.
float brute_distance(const Mask& m, int i, int j, int k, std::uint8_t value) {
  const auto& n = m.geometry.size;
  const Vec3& s = m.geometry.spacing_mm;
  double best = std::numeric_limits<double>::infinity();
  for (int c = 0; c < n[2]; ++c)
    for (int b = 0; b < n[1]; ++b)
      for (int a = 0; a < n[0]; ++a)
        if (m.at(a, b, c) == value)
          best = std::min(best, Vec3((a - i) * s.x(), (b - j) * s.y(), (c - k) * s.z()).norm());
  return static_cast<float>(best);
}

Mask random_mask(std::uint32_t seed, double fill) {
  ImageGeometry g;
  g.size = {9, 7, 6};
  g.spacing_mm = Vec3(0.7, 1.3, 2.9);  // anisotropic on purpose
  Mask m(g, 0);
  std::mt19937 rng(seed);
  std::bernoulli_distribution on(fill);
  for (auto& v : m.data) v = on(rng);
  return m;
}

}  // namespace

TEST(DistanceTransform, MatchesBruteForceOnRandomAnisotropicMasks) {
  for (std::uint32_t seed = 1; seed <= 6; ++seed) {
    const Mask m = random_mask(seed, seed % 2 ? 0.05 : 0.3);
    const ImageF d = distance_to_value(m, 1);
    const auto& n = m.geometry.size;
    for (int k = 0; k < n[2]; ++k)
      for (int j = 0; j < n[1]; ++j)
        for (int i = 0; i < n[0]; ++i)
          ASSERT_NEAR(d.at(i, j, k), brute_distance(m, i, j, k, 1), 1e-4) << seed;
  }
}

TEST(DistanceTransform, EmptyMaskIsInfinitelyFar) {
  const Mask m = random_mask(3, 0.0);
  const ImageF d = distance_to_value(m, 1);
  for (float v : d.data) EXPECT_TRUE(std::isinf(v));
}

TEST(DistanceTransform, SignedDistanceIsNegativeInsidePositiveOutside) {
  const Mask m = random_mask(11, 0.4);
  const ImageF sd = signed_distance(m);
  const auto& n = m.geometry.size;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        if (m.at(i, j, k)) {
          EXPECT_LT(sd.at(i, j, k), 0);
          EXPECT_NEAR(-sd.at(i, j, k), brute_distance(m, i, j, k, 0), 1e-4);
        } else {
          EXPECT_GT(sd.at(i, j, k), 0);
        }
      }
}
