// The surface stays simulation-ready on shapes the balloon finds hard: ridges, narrow parts, a
// ridged cavity seeded from inside. Where the balloon's own remeshing cannot keep the mesh
// even, the final isotropic remesh does.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "medspring/image/phantom.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/mesh/quality.hpp"
#include "medspring/mesh/self_intersection.hpp"
#include "medspring/mesh/topology.hpp"
#include "medspring/segment/segment_volume.hpp"

using namespace medspring;

namespace {

void expect_ready(const SegmentResult& r) {
  const TopologyReport t = check_topology(r.surface);
  EXPECT_TRUE(t.closed && t.manifold && t.outward) << t.problems();
  EXPECT_EQ(count_self_intersections(r.surface), 0);
  const MeshQuality q = measure_quality(r.surface);
  EXPECT_LE(q.edge_cv, 0.25);
  EXPECT_GE(q.valence6_fraction, 0.7);
  EXPECT_TRUE(r.readiness.missed.empty()) << r.readiness.missed.front();
  EXPECT_DOUBLE_EQ(r.readiness.edge_cv, q.edge_cv);
  EXPECT_DOUBLE_EQ(r.readiness.valence6, q.valence6_fraction);
}

ImageGeometry grid(int n, double h) {
  ImageGeometry g;
  g.size = {n, n, n};
  g.spacing_mm = Vec3::Constant(h);
  g.origin_mm = Vec3::Constant(-0.5 * (n - 1) * h);
  return g;
}

SegmentResult fit(const ImageF& labels) {
  SegmentOptions o = default_segment_options(labels.geometry);
  o.balloon.progress = false;
  return segment_from_label(labels, 1, o);
}

}  // namespace

TEST(SurfaceReady, ABallWithDeepRidges) {
  ImageF labels(grid(56, 1.0), 0.f);
  const auto& n = labels.geometry.size;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const Vec3 p = labels.geometry.index_to_lps(Vec3(i, j, k));
        // Ten ridges around z, a third of the radius deep, and bumps along them.
        const double phi = std::atan2(p.y(), p.x());
        const double r = 20.0 * (1 - 0.33 * std::pow(0.5 + 0.5 * std::cos(10 * phi), 4)) +
                         1.5 * std::sin(0.6 * p.z());
        labels.at(i, j, k) = std::hypot(p.x(), p.y()) < r && std::abs(p.z()) < 22;
      }
  expect_ready(fit(labels));
}

TEST(SurfaceReady, ADumbbellWithANarrowNeck) {
  ImageF labels(grid(64, 1.0), 0.f);
  const auto& n = labels.geometry.size;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const Vec3 p = labels.geometry.index_to_lps(Vec3(i, j, k));
        const bool ball = (p - Vec3(0, 0, 15)).norm() < 13 || (p - Vec3(0, 0, -15)).norm() < 13;
        const bool neck = std::hypot(p.x(), p.y()) < 4.5 && std::abs(p.z()) < 16;
        labels.at(i, j, k) = ball || neck;
      }
  expect_ready(fit(labels));
}

TEST(SurfaceReady, ACavityWithARoughPittedWallSeededFromInside) {
  // Bright blood in a cavity whose wall is pitted all over, with sharp crevices between the
  // pits (where the sines vanish), inside a muscular wall in fat: the balloon's own remeshing
  // is rejected in the crevices (it would make the surface cross itself), so its mesh grows
  // uneven; the final remesh makes it even.
  ImageF ct(grid(90, 1.0), -90.f);
  const auto& n = ct.geometry.size;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const Vec3 p = ct.geometry.index_to_lps(Vec3(i, j, k));
        const double phi = std::atan2(p.y(), p.x());
        const double theta = std::acos(std::clamp(p.z() / std::max(p.norm(), 1e-9), -1.0, 1.0));
        const double r =
            30 * (1 - 0.4 * std::pow(std::abs(std::sin(8 * phi) * std::sin(8 * theta)), 0.3));
        ct.at(i, j, k) = p.norm() < r ? 350.f : (p.norm() < 40 ? 50.f : -90.f);
      }
  SegmentOptions o = default_segment_options(ct.geometry);
  o.balloon.progress = false;
  const SegmentResult r = segment_from_seed(ct, Vec3::Zero(), o);
  std::printf(
      "pitted cavity: the balloon's edge CV %.3f, valence six %.2f; after the final "
      "remesh %.3f, %.2f\n",
      r.readiness.balloon_edge_cv, r.readiness.balloon_valence6, r.readiness.edge_cv,
      r.readiness.valence6);
  EXPECT_GT(r.readiness.balloon_edge_cv, 0.25);
  EXPECT_TRUE(r.readiness.remeshed);
  expect_ready(r);
}

TEST(SurfaceReady, TheHeartPhantomsRidgedCavitySeededFromInside) {
  // Contrast-enhanced blood, the cavity's wall ridged by trabeculae and papillary muscles.
  HeartPhantomOptions o;
  o.blood_hu = 350;
  o.size = {75, 75, 57};
  o.spacing_mm = Vec3(2, 2, 2.67);
  o.supersample = 2;
  const HeartPhantom p = make_heart_phantom(o);
  SegmentOptions so = default_segment_options(p.ct.geometry);
  so.balloon.progress = false;
  const SegmentResult r = segment_from_seed(p.ct, p.center_lps, so);
  expect_ready(r);
}

TEST(SurfaceReady, AnUnevenMeshIsRemeshedOnItself) {
  // An icosphere squashed into a disc: edges of very different lengths.
  TriMesh s = make_icosphere(3, 10.0);
  transform(s, Vec3(1.0, 1.0, 0.25).asDiagonal(), Vec3::Zero());
  const double before = measure_quality(s).edge_cv;
  ASSERT_GT(before, 0.25);
  const TriMesh original = s;
  const SurfaceReadiness r = make_simulation_ready(s);
  EXPECT_TRUE(r.remeshed);
  EXPECT_DOUBLE_EQ(r.balloon_edge_cv, before);
  EXPECT_LT(r.edge_cv, 0.25);
  EXPECT_TRUE(r.closed);
  EXPECT_EQ(r.self_intersections, 0);
  // On the surface it was: every vertex within a tenth of an edge of the squashed sphere.
  for (const Vec3& v : s.vertices) {
    const double e = std::pow(v.x() / 10, 2) + std::pow(v.y() / 10, 2) + std::pow(v.z() / 2.5, 2);
    EXPECT_NEAR(std::sqrt(e), 1.0, 0.06);
  }
}

TEST(SurfaceReady, AnEvenMeshIsLeftAsItIs) {
  TriMesh s = make_icosphere(3, 10.0);
  const TriMesh before = s;
  const SurfaceReadiness r = make_simulation_ready(s);
  EXPECT_FALSE(r.remeshed);
  EXPECT_TRUE(r.missed.empty());
  EXPECT_EQ(s.vertices, before.vertices);
}
