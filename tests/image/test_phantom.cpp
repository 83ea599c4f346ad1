#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "medspring/image/distance_transform.hpp"
#include "medspring/image/mask_ops.hpp"
#include "medspring/image/phantom.hpp"

using namespace medspring;

namespace {

const KidneyPhantom& phantom() {
  static const KidneyPhantom p = make_kidney_phantom();
  return p;
}

double mean_where(const ImageF& v, const Mask& m, bool inside) {
  double s = 0;
  long n = 0;
  for (size_t i = 0; i < v.data.size(); ++i)
    if ((m.data[i] != 0) == inside) {
      s += v.data[i];
      ++n;
    }
  return s / n;
}

}  // namespace

TEST(Phantom, KidneyIsOneComponentInsideTheVolume) {
  const KidneyPhantom& p = phantom();
  std::vector<int> labels;
  std::vector<std::size_t> sizes;
  EXPECT_EQ(label_components(p.truth, labels, sizes), 1);
  EXPECT_FALSE(touches_border(p.truth));
  const double ml = count_set(p.truth) * p.truth.geometry.voxel_volume_ml();
  // A bean of semi-axes 27 x 21 x 52 mm less its hilum: between 70% and 100% of the ellipsoid.
  const double ellipsoid_ml = 4.0 / 3.0 * M_PI * 27 * 21 * 52 / 1000.0;
  EXPECT_GT(ml, 0.7 * ellipsoid_ml);
  EXPECT_LT(ml, 1.0 * ellipsoid_ml);
}

TEST(Phantom, IntensitiesAreCtLike) {
  const KidneyPhantom& p = phantom();
  // Deep inside the parenchyma (eroded by the blur) the mean is the parenchyma's HU.
  const Vec3i c = p.truth.geometry.lps_to_index(p.center_lps).array().round().cast<int>();
  double s = 0;
  int n = 0;
  for (int k = -2; k <= 2; ++k)
    for (int j = -2; j <= 2; ++j)
      for (int i = -2; i <= 2; ++i, ++n) s += p.ct.at(c.x() + i, c.y() + j, c.z() + k);
  EXPECT_NEAR(s / n, 30.0, 4.0);
  EXPECT_LT(mean_where(p.ct, p.truth, false), -100.0);  // fat and air outside
  const Vec3 air = p.ct.geometry.lps_to_index(p.air_lps);
  EXPECT_LT(
      p.ct.at(static_cast<int>(air.x()), static_cast<int>(air.y()), static_cast<int>(air.z())),
      -900);
}

TEST(Phantom, MaskMatchesTheAnalyticShapeAndSeedsAreWhereTheySay) {
  const KidneyPhantom& p = phantom();
  KidneyPhantomOptions o;
  EXPECT_TRUE(phantom_kidney_contains(o, p.center_lps));
  EXPECT_FALSE(phantom_kidney_contains(o, p.hilum_lps));  // sinus fat
  const ImageGeometry& g = p.truth.geometry;
  for (int k = 0; k < g.size[2]; k += 7)
    for (int j = 0; j < g.size[1]; j += 5)
      for (int i = 0; i < g.size[0]; i += 3)
        ASSERT_EQ(p.truth.at(i, j, k) != 0,
                  phantom_kidney_contains(o, g.index_to_lps(Vec3(i, j, k))));
}

TEST(Phantom, IsDeterministicForASeedAndVariesWithIt) {
  KidneyPhantomOptions small;
  small.size = {40, 40, 30};
  small.spacing_mm = Vec3(3, 3, 4);
  const KidneyPhantom a = make_kidney_phantom(small), b = make_kidney_phantom(small);
  EXPECT_EQ(a.ct.data, b.ct.data);
  small.seed = 2;
  EXPECT_NE(make_kidney_phantom(small).ct.data, a.ct.data);
}

namespace {

const HeartPhantom& heart() {
  static const HeartPhantom p = [] {
    HeartPhantomOptions o;
    o.supersample = 1;  // the shape, not the partial volume, is under test
    return make_heart_phantom(o);
  }();
  return p;
}

}  // namespace

TEST(HeartPhantom, IsHeartSizedRounderAndThickWalled) {
  const HeartPhantom& p = heart();
  const ImageGeometry& g = p.truth.geometry;
  std::vector<int> labels;
  std::vector<std::size_t> sizes;
  EXPECT_EQ(label_components(p.truth, labels, sizes), 1);
  EXPECT_FALSE(touches_border(p.truth));
  // Extents along the principal axes of the organ's voxels: about 12 x 9 x 9 cm.
  std::vector<Vec3> pts;
  Vec3 mean = Vec3::Zero();
  for (int k = 0; k < g.size[2]; ++k)
    for (int j = 0; j < g.size[1]; ++j)
      for (int i = 0; i < g.size[0]; ++i)
        if (p.truth.at(i, j, k)) {
          pts.push_back(g.index_to_lps(Vec3(i, j, k)));
          mean += pts.back();
        }
  mean /= static_cast<double>(pts.size());
  Mat3 cov = Mat3::Zero();
  for (const Vec3& q : pts) cov += (q - mean) * (q - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(cov);
  Vec3 lo = Vec3::Constant(1e300), hi = -lo;
  for (const Vec3& q : pts) {
    const Vec3 c = eig.eigenvectors().transpose() * (q - mean);
    lo = lo.cwiseMin(c);
    hi = hi.cwiseMax(c);
  }
  const Vec3 extent = hi - lo;  // ascending eigenvalues: the long axis last
  EXPECT_NEAR(extent.z(), 120, 8);
  EXPECT_NEAR(extent.y(), 92, 8);
  EXPECT_NEAR(extent.x(), 92, 8);
  // A thick wall: the cavity lies inside, at least 8 mm from the outside everywhere, and holds a
  // sixth to two fifths of the organ.
  const ImageF depth = distance_to_value(p.truth, 0);
  std::size_t cavity = 0;
  for (size_t i = 0; i < p.cavity.data.size(); ++i)
    if (p.cavity.data[i]) {
      ++cavity;
      ASSERT_TRUE(p.truth.data[i]);
      ASSERT_GE(depth.data[i], 8.0);
      ASSERT_EQ(p.labels.data[i], 2.f);
    }
  const double share = static_cast<double>(cavity) / count_set(p.truth);
  EXPECT_GT(share, 1.0 / 6);
  EXPECT_LT(share, 0.4);
  EXPECT_EQ(heart_phantom_part(HeartPhantomOptions{}, p.center_lps), 2);
}

TEST(HeartPhantom, NativeBloodIsAsDenseAsTheWallAndContrastSetsItApart) {
  HeartPhantomOptions o;
  o.supersample = 1;
  o.size = {50, 50, 38};
  o.spacing_mm = Vec3(3, 3, 4);
  const HeartPhantom native = make_heart_phantom(o);
  auto mean_in = [](const HeartPhantom& p, float label) {
    double s = 0;
    long n = 0;
    for (size_t i = 0; i < p.labels.data.size(); ++i)
      if (p.labels.data[i] == label) {
        s += p.ct.data[i];
        ++n;
      }
    return s / n;
  };
  EXPECT_NEAR(mean_in(native, 2) - mean_in(native, 1), 0.0, 15.0);
  o.blood_hu = 350;
  const HeartPhantom contrast = make_heart_phantom(o);
  EXPECT_GT(mean_in(contrast, 2) - mean_in(contrast, 1), 200.0);
  EXPECT_EQ(native.truth.data, contrast.truth.data);
}
