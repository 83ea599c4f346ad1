#include <gtest/gtest.h>

#include "medspring/core/error.hpp"
#include "medspring/image/mask_metrics.hpp"
#include "medspring/image/phantom.hpp"
#include "medspring/mesh/quality.hpp"
#include "medspring/mesh/self_intersection.hpp"
#include "medspring/mesh/topology.hpp"
#include "medspring/segment/segment_volume.hpp"

using namespace medspring;

namespace {

const KidneyPhantom& phantom() {
  static const KidneyPhantom p = make_kidney_phantom();
  return p;
}

SegmentOptions defaults(const ImageGeometry& g) {
  SegmentOptions o = default_segment_options(g);
  o.balloon.progress = false;
  return o;
}

// The guarantees every balloon surface carries.
void expect_simulation_ready(const TriMesh& s) {
  const TopologyReport t = check_topology(s);
  EXPECT_TRUE(t.closed) << t.problems();
  EXPECT_TRUE(t.manifold) << t.problems();
  EXPECT_TRUE(t.outward) << t.problems();
  EXPECT_EQ(t.genus, 0);
  EXPECT_EQ(t.components, 1);
  EXPECT_EQ(count_self_intersections(s), 0);
  const MeshQuality q = measure_quality(s);
  EXPECT_LE(q.edge_cv, 0.25);
  EXPECT_GE(q.valence6_fraction, 0.7);
}

}  // namespace

TEST(BalloonPhantom, SegmentsTheKidneyFromItsCentre) {
  const KidneyPhantom& p = phantom();
  SegmentOptions o = defaults(p.ct.geometry);
  o.balloon.snapshots = {0, 50, 100};
  const SegmentResult r = segment_from_seed(p.ct, p.center_lps, o);
  EXPECT_EQ(r.balloon.status, BalloonStatus::Converged);
  expect_simulation_ready(r.surface);
  const MaskComparison c = compare_masks(r.mask, p.truth);
  EXPECT_GE(c.dice, 0.95);
  EXPECT_LE(c.mean_surface_distance_mm, 1.0);
  // The organ model found the parenchyma (30 HU) and not the fat around it.
  EXPECT_NEAR(r.model.mean, 30.0, 5.0);
  // Snapshots at the asked iterations, growing.
  ASSERT_EQ(r.balloon.snapshots.size(), 3u);
  EXPECT_EQ(r.balloon.snapshots[1].iteration, 50);
  EXPECT_LT(signed_volume(r.balloon.snapshots[0].mesh), signed_volume(r.balloon.snapshots[1].mesh));
  // The mesh volume and the mask volume agree.
  EXPECT_NEAR(signed_volume(r.surface) / 1000.0, c.volume_a_ml, 0.03 * c.volume_a_ml);
}

TEST(BalloonPhantom, SeedInTheSinusFatStillFindsTheParenchyma) {
  const KidneyPhantom& p = phantom();
  const SegmentResult r = segment_from_seed(p.ct, p.hilum_lps, defaults(p.ct.geometry));
  EXPECT_GT((r.start_lps - r.seed_lps).norm(), 0.0);  // it moved to organ-like tissue
  EXPECT_GE(compare_masks(r.mask, p.truth).dice, 0.95);
  expect_simulation_ready(r.surface);
}

TEST(BalloonPhantom, TargetVertexCountIsMet) {
  const KidneyPhantom& p = phantom();
  SegmentOptions o = defaults(p.ct.geometry);
  o.output_vertices = 458;  // the paper's kidney
  const SegmentResult r = segment_from_seed(p.ct, p.center_lps, o);
  EXPECT_NEAR(r.surface.num_vertices(), 458, 0.15 * 458);
  expect_simulation_ready(r.surface);
  EXPECT_GE(compare_masks(r.mask, p.truth).dice, 0.9);
}

TEST(BalloonPhantom, FitsTheExactMaskAsALabelMap) {
  const KidneyPhantom& p = phantom();
  ImageF labels(p.truth.geometry, 0.f);
  for (size_t i = 0; i < labels.data.size(); ++i) labels.data[i] = p.truth.data[i] ? 7.f : 0.f;
  const SegmentResult r = segment_from_label(labels, 7, defaults(labels.geometry));
  EXPECT_GE(compare_masks(r.mask, p.truth).dice, 0.97);
  expect_simulation_ready(r.surface);
  EXPECT_THROW(segment_from_label(labels, 4, defaults(labels.geometry)), InputError);
}

TEST(BalloonPhantom, BadSeedsAreInputErrors) {
  const KidneyPhantom& p = phantom();
  const SegmentOptions o = defaults(p.ct.geometry);
  EXPECT_THROW(segment_from_seed(p.ct, Vec3(1e4, 0, 0), o), InputError);  // outside the volume
  try {
    segment_from_seed(p.ct, p.air_lps, o);
    FAIL() << "a seed in air must be refused";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("air"), std::string::npos) << e.what();
  }
}

TEST(BalloonPhantom, IsDeterministic) {
  const KidneyPhantom& p = phantom();
  const SegmentResult a = segment_from_seed(p.ct, p.center_lps, defaults(p.ct.geometry));
  const SegmentResult b = segment_from_seed(p.ct, p.center_lps, defaults(p.ct.geometry));
  EXPECT_EQ(a.surface.vertices, b.surface.vertices);
  EXPECT_EQ(a.surface.faces, b.surface.faces);
}
