#include "medspring/segment/segment_volume.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <sstream>

#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"
#include "medspring/image/distance_transform.hpp"
#include "medspring/image/filters.hpp"
#include "medspring/image/mask_ops.hpp"
#include "medspring/mesh/aabb_tree.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/mesh/quality.hpp"
#include "medspring/mesh/remesh.hpp"
#include "medspring/mesh/self_intersection.hpp"
#include "medspring/mesh/topology.hpp"
#include "medspring/segment/mesh_to_mask.hpp"

namespace medspring {

namespace {

// The balloon's finest edge, as a share of the smallest voxel (its own floor on --edge-mm):
// finer edges only interpolate between voxels.
constexpr double kFinestEdgeVoxels = 0.25;
// The final remesh runs where the mesh misses a bound or comes this close to the edge-length
// bound, so an organ at its edge (a liver's CV 0.23) is brought well inside it. Valence six
// needs no margin: the mesh only comes close to its bound once resampled to a few hundred
// points, where the remesh would gain nothing.
constexpr double kRemeshMarginCv = 0.03, kRemeshMarginValence6 = 0.0;
// Rounds of split, collapse, flip and relaxation: as many as resampling a surface takes to
// settle on an even mesh (resample_to_vertex_count()'s second passes).
constexpr int kFinalRemeshRounds = 6;
// Smoothing passes that may open a fold the remesh left in a crevice; each moves only the
// faces that cross and their neighbours.
constexpr int kUntanglePasses = 10;
// Image smoothing: half the largest voxel, at least a millimetre (noise, not edges, goes).
constexpr double kSmoothingVoxels = 0.5, kMinSmoothingMm = 1.0;
// The balloon's largest move per iteration, as a share of the smallest voxel: it never steps
// over a one-voxel fat plane.
constexpr double kStepVoxels = 0.4;
// With adapt_model, the organ model is re-learned every this many iterations, once the balloon
// holds this many voxels (enough to speak for the organ).
constexpr int kAdaptEvery = 12;
constexpr size_t kAdaptMinVoxels = 200;
// Refinement finds an edge only where inside and outside differ by this many noise sigmas.
constexpr double kMinContrastSigmas = 3.0;
// A seed is organ-like where the pressure exceeds this; a start found near it needs this
// pressure and its six neighbours that much.
constexpr double kSeedPressure = 0.25, kStartPressure = 0.5;
// The starting sphere: as large as this share of its surface stays organ-like allows, from
// 0.75 to 4 voxels in radius (large enough to be a mesh, small enough to stay inside).
constexpr double kOrganLikeShare = 0.9, kStartRadiusVoxels[2] = {0.75, 4.0};
// Refinement may move the grown surface this many voxels (a blurred step edge's half-width).
constexpr double kRefineBandVoxels = 1.5;
// CT: an image spanning air (at most -900 HU) to dense tissue (100 HU and up); a seed whose
// neighbourhood's mode is under -400 HU lies in air or lung.
constexpr double kAirHu = -900, kDenseHu = 100, kLungHu = -400;
// The edge scale K: this share of the organ's intensity range per voxel, so noise inside the
// organ barely slows the balloon and a step to fat nearly stops it.
constexpr double kEdgeScaleShare = 0.25;
// A label map is smoothed by half its smallest voxel: its staircase goes, its shape stays.
constexpr double kLabelSmoothingVoxels = 0.5;
// An error that lists a label map's ids stops here.
constexpr size_t kLabelsListed = 40;

}  // namespace

double default_smoothing_mm(const ImageGeometry& grid) {
  return std::max(kMinSmoothingMm, kSmoothingVoxels * grid.spacing_mm.maxCoeff());
}
double default_edge_mm(const ImageGeometry& grid) {
  return grid.spacing_mm.mean();
}

double finest_edge_mm(const ImageGeometry& grid) {
  return kFinestEdgeVoxels * grid.spacing_mm.minCoeff();
}

int max_vertices_for(double area_mm2, const ImageGeometry& grid) {
  // edge_for_vertex_count() inverted: 2V - 4 equilateral faces of side L cover the area.
  const double L = finest_edge_mm(grid);
  return static_cast<int>(std::floor((4.0 * area_mm2 / (std::sqrt(3.0) * L * L) + 4.0) / 2.0));
}

SurfaceReadiness make_simulation_ready(TriMesh& surface, const SurfaceBounds& bounds) {
  SurfaceReadiness s;
  s.bounds = bounds;
  const MeshQuality before = measure_quality(surface);
  s.balloon_edge_cv = before.edge_cv;
  s.balloon_valence6 = before.valence6_fraction;
  if (before.edge_cv > bounds.max_edge_cv - kRemeshMarginCv ||
      before.valence6_fraction < bounds.min_valence6 + kRemeshMarginValence6) {
    TriMesh remeshed = surface;
    const AabbTree on(surface);
    RemeshOptions ro;
    // At the mesh's own mean edge: as many vertices as it has (the count asked of a resampled
    // surface is kept), spread evenly.
    ro.target_edge = before.edge_mean;
    ro.rounds = kFinalRemeshRounds;
    ro.project = [&](const Vec3& p) { return on.closest_point(p).point; };
    remesh_isotropic(remeshed, ro);
    // Projection can fold a vertex into the far wall of a crevice narrower than an edge.
    untangle_self_intersections(remeshed, kUntanglePasses);
    const TopologyReport t = check_topology(remeshed);
    const MeshQuality after = measure_quality(remeshed);
    if (t.closed && t.manifold && t.oriented && find_self_intersections(remeshed, 1).empty() &&
        after.edge_cv < before.edge_cv) {
      surface = std::move(remeshed);
      s.remeshed = true;
    }
  }
  if (!find_self_intersections(surface, 1).empty()) {
    // A fold the balloon left (a fin: two faces closed flat on each other) opens under the
    // same local smoothing; kept only if it clears them all.
    TriMesh opened = surface;
    if (untangle_self_intersections(opened, kUntanglePasses) == 0) {
      surface = std::move(opened);
      s.untangled = true;
    }
  }
  const MeshQuality q = s.remeshed || s.untangled ? measure_quality(surface) : before;
  const TopologyReport t = check_topology(surface);
  s.edge_cv = q.edge_cv;
  s.valence6 = q.valence6_fraction;
  s.closed = t.closed && t.manifold && t.oriented;
  s.self_intersections = count_self_intersections(surface);
  if (!s.closed) s.missed.push_back("not a closed, oriented 2-manifold (" + t.problems() + ")");
  if (s.self_intersections > 0)
    s.missed.push_back(std::to_string(s.self_intersections) + " self-intersecting face pairs");
  if (s.edge_cv > bounds.max_edge_cv)
    s.missed.push_back(
        fmt::format("edge-length CV {:.3f} above {:.2f}", s.edge_cv, bounds.max_edge_cv));
  if (s.valence6 < bounds.min_valence6)
    s.missed.push_back(fmt::format("{:.0f}% of vertices of valence six, under {:.0f}%",
                                   100 * s.valence6, 100 * bounds.min_valence6));
  return s;
}

SegmentOptions default_segment_options(const ImageGeometry& grid) {
  SegmentOptions o;
  o.balloon.edge_mm = default_edge_mm(grid);
  o.balloon.step_mm = kStepVoxels * grid.spacing_mm.minCoeff();
  return o;
}

namespace {

std::string fmt_point(const Vec3& p) {
  std::ostringstream s;
  s.precision(1);
  s << std::fixed << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  return s.str();
}

// Edge stopping function g = 1 / (1 + (|grad I| / K)^2) (Caselles, Kimmel & Sapiro 1997):
// near 1 inside a homogeneous organ, near 0 on strong edges. The edge potential is 1 - g.
struct EdgeMap {
  ImageF stop;  // g
  void build(const ImageF& smoothed, double K) {
    stop = gradient_magnitude(smoothed);
    for (float& v : stop.data) v = static_cast<float>(1.0 / (1.0 + (v / K) * (v / K)));
  }
  double stopping(const Vec3& ijk) const { return sample_trilinear(stop, ijk); }
  Vec3 gradient(const Vec3& ijk) const { return -sample_gradient(stop, ijk); }
};

// Pressure from the organ's intensity model on the smoothed image. Inflation is slowed by the
// edge stopping function, so the balloon does not creep along the partial-volume rim of a
// neighbouring structure, whose intensity passes through the organ's range.
class IntensityDriver : public BalloonDriver {
 public:
  IntensityDriver(const ImageF& smoothed, IntensityModel model, bool adapt, double edge_scale)
      : m_image(smoothed), m_model(model), m_adapt(adapt) {
    m_edges.build(smoothed, edge_scale);
  }
  double pressure(const Vec3& ijk) const override {
    const double p = m_model.pressure(sample_trilinear(m_image, ijk));
    return p > 0 ? p * m_edges.stopping(ijk) : p;
  }
  Vec3 edge_gradient(const Vec3& ijk) const override { return m_edges.gradient(ijk); }
  void update(const TriMesh& surface, int iteration) override {
    if (!m_adapt || iteration % kAdaptEvery != 0) return;
    // Re-learn from the balloon's interior once it holds enough voxels to speak for the organ.
    const Mask inside = mesh_to_mask(surface, m_image.geometry);
    const std::vector<float> values = sample_mask(m_image, inside);
    if (values.size() < kAdaptMinVoxels) return;
    // The interior's mode replaces the seed's; the bounds keep their distance from it.
    const IntensityModel learned = density_mode(values, 0, m_model.tolerance);
    const double shift = learned.mean - m_model.mean;
    m_model.mean += shift;
    m_model.lower += shift;
    m_model.upper += shift;
  }
  const IntensityModel& model() const { return m_model; }

 private:
  const ImageF& m_image;
  IntensityModel m_model;
  bool m_adapt;
  EdgeMap m_edges;
};

// Pressure from a binary mask: +1 inside, -1 outside, smooth across the boundary.
class MaskDriver : public BalloonDriver {
 public:
  MaskDriver(const ImageF& smoothed_mask, double edge_scale) : m_mask(smoothed_mask) {
    m_edges.build(smoothed_mask, edge_scale);
  }
  double pressure(const Vec3& ijk) const override {
    return 2.0 * sample_trilinear(m_mask, ijk) - 1.0;
  }
  Vec3 edge_gradient(const Vec3& ijk) const override { return m_edges.gradient(ijk); }

 private:
  const ImageF& m_mask;
  EdgeMap m_edges;
};

// Refinement: region competition with local statistics (a local Chan-Vese). Around the grown
// surface, the organ's intensity just inside and the neighbour's just outside are averaged
// over a few voxels; the surface moves to the midpoint between them, which is where a blurred
// step edge really lies, whatever the neighbour is (fat, liver, muscle). Where the two sides
// look alike there is no edge to find and the pressure fades to zero. The surface may move at
// most `band` from the grown one, so refinement cannot leak.
class LocalContrastDriver : public BalloonDriver {
 public:
  LocalContrastDriver(const ImageF& smoothed, const Mask& grown, double band, double noise_sigma)
      : m_image(smoothed), m_band(band), m_min_contrast(kMinContrastSigmas * noise_sigma) {
    const ImageGeometry& g = smoothed.geometry;
    m_distance = signed_distance(grown);
    const double s = g.spacing_mm.maxCoeff();
    // Intensity-weighted and plain indicators of a shell 1-3 voxels inside the grown surface
    // (surely organ) and one just beyond the band (surely not: the true edge lies within).
    ImageF in_sum(g, 0.f), in_w(g, 0.f), out_sum(g, 0.f), out_w(g, 0.f);
    for (size_t i = 0; i < g.num_voxels(); ++i) {
      const float d = m_distance.data[i];
      if (d <= -s && d >= -3 * s) {
        in_sum.data[i] = smoothed.data[i];
        in_w.data[i] = 1;
      } else if (d >= band && d <= band + 2 * s) {
        out_sum.data[i] = smoothed.data[i];
        out_w.data[i] = 1;
      }
    }
    // Normalised convolution: local means of each shell, needed only near the surface, so
    // only the grown mask's box (plus the band and the kernel's reach) is smoothed.
    const double reach = 2.0 * s;
    Vec3i lo(g.size[0], g.size[1], g.size[2]), hi(-1, -1, -1);
    for (int k = 0; k < g.size[2]; ++k)
      for (int j = 0; j < g.size[1]; ++j)
        for (int i = 0; i < g.size[0]; ++i)
          if (grown.at(i, j, k)) {
            lo = lo.cwiseMin(Vec3i(i, j, k));
            hi = hi.cwiseMax(Vec3i(i, j, k));
          }
    for (int a = 0; a < 3; ++a) {
      const int margin = static_cast<int>(std::ceil((band + 3 * s + 3 * reach) / g.spacing_mm[a]));
      lo[a] -= margin;
      hi[a] += margin;
    }
    m_inside = normalised(gaussian_smooth_box(in_sum, reach, lo, hi),
                          gaussian_smooth_box(in_w, reach, lo, hi));
    m_outside = normalised(gaussian_smooth_box(out_sum, reach, lo, hi),
                           gaussian_smooth_box(out_w, reach, lo, hi));
  }
  double pressure(const Vec3& ijk) const override {
    const double d = sample_trilinear(m_distance, ijk);
    if (d > m_band) return -1.0;
    if (d < -m_band) return 1.0;
    const double a = sample_trilinear(m_inside, ijk), b = sample_trilinear(m_outside, ijk);
    const double contrast = a - b;
    if (!std::isfinite(contrast) || std::abs(contrast) < m_min_contrast) return 0.0;
    const double p = 2.0 * (sample_trilinear(m_image, ijk) - 0.5 * (a + b)) / contrast;
    return std::clamp(p, -1.0, 1.0);
  }
  Vec3 edge_gradient(const Vec3&) const override { return Vec3::Zero(); }

 private:
  static ImageF normalised(ImageF sum, const ImageF& weight) {
    for (size_t i = 0; i < sum.data.size(); ++i)
      sum.data[i] = weight.data[i] > 1e-3f ? sum.data[i] / weight.data[i]
                                           : std::numeric_limits<float>::quiet_NaN();
    return sum;
  }
  const ImageF& m_image;
  ImageF m_distance, m_inside, m_outside;
  double m_band, m_min_contrast;
};

// Radius of the largest sphere around `c` whose surface is mostly inflating, in [lo, hi].
double organ_like_radius(const BalloonDriver& driver, const ImageGeometry& g, const Vec3& c,
                         double lo, double hi) {
  const TriMesh probe = make_icosphere(2);
  double best = lo;
  for (double r = lo; r <= hi + 1e-9; r += 0.25 * lo) {
    int good = 0;
    for (const Vec3& d : probe.vertices) good += driver.pressure(g.lps_to_index(c + r * d)) > 0;
    if (good < kOrganLikeShare * probe.num_vertices()) break;
    best = r;
  }
  return best;
}

// Nearest voxel to the seed (within `radius_mm`) where the pressure is clearly positive in a
// small neighbourhood: the balloon starts there when the seed itself is not organ-like (for
// example the renal sinus, the fat at the centre of a C-shaped kidney).
bool find_organ_start(const BalloonDriver& driver, const ImageGeometry& g, const Vec3& seed,
                      double radius_mm, Vec3& start) {
  const Vec3 c = g.lps_to_index(seed);
  double best = 1e300;
  Vec3i lo, hi;
  for (int a = 0; a < 3; ++a) {
    const double r = radius_mm / g.spacing_mm[a];
    lo[a] = std::max(1, static_cast<int>(std::floor(c[a] - r)));
    hi[a] = std::min(g.size[a] - 2, static_cast<int>(std::ceil(c[a] + r)));
  }
  for (int k = lo.z(); k <= hi.z(); ++k)
    for (int j = lo.y(); j <= hi.y(); ++j)
      for (int i = lo.x(); i <= hi.x(); ++i) {
        const Vec3 p = g.index_to_lps(Vec3(i, j, k));
        const double d = (p - seed).norm();
        if (d > radius_mm || d >= best) continue;
        bool ok = driver.pressure(Vec3(i, j, k)) > kStartPressure;
        for (int a = 0; a < 3 && ok; ++a)
          for (int s : {-1, 1}) {
            Vec3 q(i, j, k);
            q[a] += s;
            if (driver.pressure(q) <= kSeedPressure) ok = false;
          }
        if (ok) {
          best = d;
          start = p;
        }
      }
  return best < 1e300;
}

void check_status(const BalloonResult& b, const SegmentOptions& o) {
  if (b.status == BalloonStatus::ReachedBorder)
    throw InputError(
        o.seed_name,
        "the balloon leaked to the edge of the image after " + std::to_string(b.iterations) +
            " iterations; expected a seed inside an organ that the image contains whole");
  if (b.status == BalloonStatus::Collapsed)
    throw InputError(
        o.seed_name,
        "the balloon collapsed: the region around the seed does not look like an organ");
  if (b.status == BalloonStatus::MaxIterations)
    logger().warn("balloon stopped at the iteration limit ({}) before it converged", b.iterations);
}

// Even where the balloon could not keep it so; for a coarser model (the paper's 458 points),
// resampled from the finished surface, so it keeps the fine surface's accuracy.
void finish_surface(SegmentResult& r, const ImageGeometry& g, const SegmentOptions& o) {
  if (o.output_vertices <= 0) {
    r.readiness = make_simulation_ready(r.surface);
  } else {
    const double area = surface_area(r.surface);
    if (const int most = max_vertices_for(area, g); o.output_vertices > most)
      throw InputError(fmt::format("--vertices {}", o.output_vertices),
                       fmt::format("the surface ({:.0f} mm2) would have edges of {:.2f} mm, finer "
                                   "than the image supports (a quarter of its smallest voxel, "
                                   "{:.2f} mm); expected at most {} vertices",
                                   area, edge_for_vertex_count(area, o.output_vertices),
                                   finest_edge_mm(g), most));
    const MeshQuality balloon = measure_quality(r.surface);
    resample_to_vertex_count(r.surface, o.output_vertices);
    r.readiness = make_simulation_ready(r.surface);
    r.readiness.balloon_edge_cv = balloon.edge_cv;
    r.readiness.balloon_valence6 = balloon.valence6_fraction;
  }
  for (const std::string& m : r.readiness.missed)
    logger().warn("the surface is not simulation-ready: {}", m);
}

// Grows a balloon with `driver` from the seed, then refines it with the driver `refine`
// makes from the grown surface's mask (if given).
using RefineFactory = std::function<std::unique_ptr<BalloonDriver>(const Mask& grown, double band)>;

SegmentResult run(BalloonDriver& driver, const RefineFactory& refine, const ImageGeometry& g,
                  const Vec3& seed_lps, const SegmentOptions& o, double search_radius_mm) {
  SegmentResult r;
  r.seed_lps = seed_lps;
  r.start_lps = seed_lps;
  const double vox = g.spacing_mm.maxCoeff();
  const bool seed_ok = driver.pressure(g.lps_to_index(seed_lps)) > kSeedPressure;
  if (!seed_ok) {
    if (!find_organ_start(driver, g, seed_lps, search_radius_mm, r.start_lps))
      throw InputError(o.seed_name,
                       "nothing around the seed looks like the organ it was learned from; "
                       "expected a seed inside the organ");
    logger().info(
        "seed {} is not organ-like itself; starting the balloon {:.1f} mm away at {} (LPS)",
        fmt_point(seed_lps), (r.start_lps - seed_lps).norm(), fmt_point(r.start_lps));
  }
  r.start_radius_mm = o.initial_radius_mm > 0
                          ? o.initial_radius_mm
                          : organ_like_radius(driver, g, r.start_lps, kStartRadiusVoxels[0] * vox,
                                              kStartRadiusVoxels[1] * vox);
  BalloonOptions bo = o.balloon;
  const TriMesh initial =
      make_icosphere(std::max(1, icosphere_level_for_edge(r.start_radius_mm, bo.edge_mm, 3)),
                     r.start_radius_mm, r.start_lps);
  r.balloon = inflate_balloon(driver, g, initial, bo);
  check_status(r.balloon, o);
  r.grow_iterations = r.balloon.iterations;
  if (refine) {
    const double band = o.refine_band_mm > 0 ? o.refine_band_mm : kRefineBandVoxels * vox;
    const std::unique_ptr<BalloonDriver> refiner = refine(mesh_to_mask(r.balloon.mesh, g), band);
    BalloonOptions ro = bo;
    ro.first_iteration = r.balloon.iterations;
    ro.max_iterations = std::max(1, bo.max_iterations - r.balloon.iterations);
    ro.min_iterations = std::min(bo.min_iterations, ro.max_iterations);
    BalloonResult refined = inflate_balloon(*refiner, g, r.balloon.mesh, ro);
    check_status(refined, o);
    refined.iterations += r.balloon.iterations;
    refined.reverted_moves += r.balloon.reverted_moves;
    refined.rejected_remeshes += r.balloon.rejected_remeshes;
    refined.snapshots.insert(refined.snapshots.begin(), r.balloon.snapshots.begin(),
                             r.balloon.snapshots.end());
    refined.volume_ml.insert(refined.volume_ml.begin(), r.balloon.volume_ml.begin(),
                             r.balloon.volume_ml.end());
    r.balloon = std::move(refined);
  }
  r.surface = r.balloon.mesh;
  finish_surface(r, g, o);
  r.mask = mesh_to_mask(r.surface, g);
  return r;
}

void check_seed_inside(const ImageGeometry& g, const Vec3& seed_lps, const std::string& name) {
  const Vec3 ijk = g.lps_to_index(seed_lps);
  if (!g.contains_index(ijk)) {
    const Vec3 lo = g.index_to_lps(Vec3::Zero());
    const Vec3 hi = g.index_to_lps(Vec3(g.size[0] - 1, g.size[1] - 1, g.size[2] - 1));
    throw InputError(name, "lies outside the volume: voxel index " + fmt_point(ijk) + " of " +
                               g.describe() + " (LPS corners " + fmt_point(lo) + " to " +
                               fmt_point(hi) + ")");
  }
}

}  // namespace

SegmentResult segment_from_seed(const ImageF& image, const Vec3& seed_lps,
                                const SegmentOptions& options) {
  const ImageGeometry& g = image.geometry;
  check_seed_inside(g, seed_lps, options.seed_name);
  const double sigma = options.smoothing_mm > 0 ? options.smoothing_mm : default_smoothing_mm(g);
  const ImageF smoothed = gaussian_smooth(image, sigma);

  IntensityModel model = density_mode(sample_ball(smoothed, seed_lps, options.model_radius_mm), 0,
                                      options.tolerance_sigma);
  // A floor on sigma for noise-free images: a thousandth of the intensity range.
  const auto [mn, mx] = std::minmax_element(image.data.begin(), image.data.end());
  model.sigma = std::max(model.sigma, 1e-3 * (*mx - *mn));
  model.lower = std::min(model.lower, model.mean - model.tolerance * model.sigma);
  model.upper = std::max(model.upper, model.mean + model.tolerance * model.sigma);
  // Where the organ gives way to its neighbours: valleys of the density over a wider region.
  // CT: air and lung are not organs (HU images span air at -1000 to bone).
  const bool looks_like_ct = *mn <= kAirHu && *mx >= kDenseHu;
  if (looks_like_ct && model.mean < kLungHu)
    throw InputError(options.seed_name,
                     "lies in air or lung (about " + std::to_string(static_cast<int>(model.mean)) +
                         " HU around it); expected a seed inside a soft-tissue organ");
  logger().info(
      "organ model from the seed's {:.0f} mm neighbourhood: mode {:.1f}, sigma {:.1f}; grows "
      "within {:.1f} to {:.1f}",
      options.model_radius_mm, model.mean, model.sigma, model.lower, model.upper);
  const double K = kEdgeScaleShare * (model.upper - model.lower) / g.spacing_mm.mean();
  IntensityDriver driver(smoothed, model, options.adapt_model, K);
  RefineFactory refine;
  if (options.refine_band_mm >= 0)
    refine = [&](const Mask& grown, double band) {
      return std::make_unique<LocalContrastDriver>(smoothed, grown, band, model.sigma);
    };
  SegmentResult r = run(driver, refine, g, seed_lps, options, options.model_radius_mm);
  r.model = driver.model();
  return r;
}

SegmentResult segment_from_label(const ImageF& labels, int label, const SegmentOptions& options) {
  const Mask selected = select_label(labels, label);
  if (count_set(selected) == 0) {
    const auto ids = label_ids(labels);
    std::string present;
    for (size_t i = 0; i < ids.size() && i < kLabelsListed; ++i)
      present += fmt::format("{}{}", i ? " " : "", ids[i]);
    if (ids.size() > kLabelsListed) present += " ...";
    throw InputError(fmt::format("--label {}", label),
                     "is absent from the label map; it holds " +
                         (ids.empty() ? std::string("no labels") : "labels " + present));
  }
  std::vector<int> comp;
  std::vector<std::size_t> sizes;
  const int n = label_components(selected, comp, sizes);
  Mask organ = selected;
  if (n > 1) {
    logger().warn("label {} has {} separate parts; fitting the largest ({} of {} voxels)", label, n,
                  sizes[0], count_set(selected));
    organ = largest_component(selected);
  }
  if (touches_border(organ))
    logger().warn("label {} touches the edge of the image: the organ is cut off there", label);
  ImageF field(organ.geometry);
  for (size_t i = 0; i < field.data.size(); ++i) field.data[i] = organ.data[i];
  const double sigma = kLabelSmoothingVoxels * labels.geometry.spacing_mm.minCoeff();
  const ImageF smoothed = gaussian_smooth(field, sigma);
  // The edge scale of a 0-to-1 image.
  MaskDriver driver(smoothed, kEdgeScaleShare / labels.geometry.spacing_mm.mean());
  double depth = 0;
  const Vec3i deep = deepest_voxel(organ, &depth);
  const Vec3 seed = labels.geometry.index_to_lps(deep.cast<double>());
  SegmentOptions o = options;
  o.seed_name = fmt::format("--label {}", label);
  // An organ cut off by the image edge (a liver dome) is fitted up to that edge.
  o.balloon.stop_at_border = false;
  if (o.initial_radius_mm <= 0)
    o.initial_radius_mm = std::max(0.5 * depth, 0.5 * labels.geometry.spacing_mm.minCoeff());
  SegmentResult r = run(driver, {}, labels.geometry, seed, o, 0);
  return r;
}

}  // namespace medspring
