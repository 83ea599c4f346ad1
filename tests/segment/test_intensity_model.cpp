#include <gtest/gtest.h>

#include <random>

#include "medspring/segment/intensity_model.hpp"

using namespace medspring;

TEST(IntensityModel, RecoversAGaussian) {
  std::mt19937 rng(7);
  std::normal_distribution<float> organ(30.f, 8.f);
  std::vector<float> v(5000);
  for (float& x : v) x = organ(rng);
  const IntensityModel m = density_mode(v);
  EXPECT_NEAR(m.mean, 30.0, 1.0);
  EXPECT_NEAR(m.sigma, 8.0, 1.2);
  EXPECT_NEAR(m.lower, m.mean - 2.5 * m.sigma, 1e-9);
  EXPECT_NEAR(m.upper, m.mean + 2.5 * m.sigma, 1e-9);
}

TEST(IntensityModel, ModeIgnoresASmallerNeighbouringTissue) {
  // 70% organ at 20 HU, 30% fat at -90 HU: the mode and spread are the organ's.
  std::mt19937 rng(3);
  std::normal_distribution<float> organ(20.f, 10.f), fat(-90.f, 15.f);
  std::vector<float> v;
  for (int i = 0; i < 7000; ++i) v.push_back(organ(rng));
  for (int i = 0; i < 3000; ++i) v.push_back(fat(rng));
  const IntensityModel m = density_mode(v);
  EXPECT_NEAR(m.mean, 20.0, 2.0);
  EXPECT_NEAR(m.sigma, 10.0, 2.0);
}

TEST(IntensityModel, PressureIsPositiveInsideZeroAtBoundsNegativeBeyond) {
  IntensityModel m;
  m.mean = 10;
  m.lower = -20;
  m.upper = 30;
  EXPECT_DOUBLE_EQ(m.pressure(10), 1.0);
  EXPECT_NEAR(m.pressure(-20), 0.0, 1e-12);
  EXPECT_NEAR(m.pressure(30), 0.0, 1e-12);
  EXPECT_GT(m.pressure(0), 0.0);
  EXPECT_LT(m.pressure(35), 0.0);
  EXPECT_DOUBLE_EQ(m.pressure(500), -1.0);
  EXPECT_DOUBLE_EQ(m.pressure(-1000), -1.0);
}

TEST(IntensityModel, ConstantSamplesGiveATinySigma) {
  const IntensityModel m = density_mode(std::vector<float>(100, 42.f));
  EXPECT_DOUBLE_EQ(m.mean, 42.0);
  EXPECT_GT(m.sigma, 0.0);
  EXPECT_LT(m.sigma, 0.1);
}
