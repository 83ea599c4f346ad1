#include "medspring/medial/medial_rep.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "medspring/core/error.hpp"
#include "medspring/image/distance_transform.hpp"
#include "medspring/mesh/aabb_tree.hpp"
#include "medspring/mesh/quality.hpp"

namespace medspring {

void validate_medial_options(const MedialOptions& o) {
  if (o.atoms < 2)
    throw InputError("--atoms " + std::to_string(o.atoms), "expected at least 2 atoms");
  if (o.spokes < 3 || o.spokes > kMostSpokes)
    throw InputError("--spokes " + std::to_string(o.spokes),
                     "expected 3 to " + std::to_string(kMostSpokes) + " spokes per atom");
  if (!(o.theta_deg > 0 && o.theta_deg < 180))
    throw InputError("--theta " + std::to_string(o.theta_deg),
                     "expected an angle strictly between 0 and 180 degrees");
  if (!(o.skeleton.prune_ratio >= 0 && std::isfinite(o.skeleton.prune_ratio)))
    throw InputError("--prune-ratio " + std::to_string(o.skeleton.prune_ratio),
                     "expected a ratio >= 0");
  if (!(o.skeleton.invalidate_scale > 0 && std::isfinite(o.skeleton.invalidate_scale)))
    throw InputError("--cover-scale " + std::to_string(o.skeleton.invalidate_scale),
                     "expected a scale > 0");
}

int max_atoms(const SkeletonGraph& g, double grid_mm) {
  const int nodes = static_cast<int>(g.nodes.size());
  const int branches = static_cast<int>(g.branches.size());
  const int steps = static_cast<int>(std::floor(g.total_length() / grid_mm));
  return std::max(nodes, nodes - branches + steps);
}

std::vector<Vec3> spoke_directions(const Vec3& t, const Vec3& v, int spokes, double theta_deg) {
  const double th = theta_deg * M_PI / 180.0;
  // R_{V,AB}(theta) AB: the direction rotated by theta toward V, in their plane.
  const Vec3 first = std::cos(th) * t + std::sin(th) * v;
  std::vector<Vec3> out;
  for (int k = 0; k < spokes; ++k) {
    const double a = 2.0 * M_PI * k / spokes;
    // Rodrigues: rotate `first` about t by a.
    out.push_back(std::cos(a) * first + std::sin(a) * t.cross(first) +
                  (1 - std::cos(a)) * t.dot(first) * t);
  }
  return out;
}

namespace {

// Cap spokes fan out of an end atom in rings at these angles from its outward axis (and one
// along it): between them they cover the pole that spokes at theta = 90 leave bare.
constexpr double kCapPolarDeg[] = {30.0, 60.0};
// Casting to a mask's boundary marches in steps of half its smallest voxel (no boundary is
// stepped over) up to four times the deepest point's depth plus four voxels (past any spoke of
// an organ), then bisects this many times (to far below a micrometre).
constexpr double kCastStepVoxels = 0.5, kCastReachDepths = 4, kCastReachVoxels = 4;
constexpr int kCastBisections = 30;

// Casts from the atom to the boundary: the surface mesh when there is one, else the mask's
// signed distance (its zero level, found by marching and bisection).
class BoundaryCaster {
 public:
  BoundaryCaster(const Mask& mask, const TriMesh* surface) : m_sd(signed_distance(mask)) {
    if (surface) m_tree = std::make_unique<AabbTree>(*surface);
    m_step = kCastStepVoxels * mask.geometry.spacing_mm.minCoeff();
    m_reach = 0;
    for (float v : m_sd.data) m_reach = std::max(m_reach, static_cast<double>(-v));
    m_reach = kCastReachDepths * m_reach + kCastReachVoxels * mask.geometry.spacing_mm.maxCoeff();
  }
  double signed_distance_at(const Vec3& p) const {
    const Vec3 ijk = m_sd.geometry.lps_to_index(p);
    if (!m_sd.geometry.contains_index(ijk)) return m_step;  // beyond the image: outside
    return sample_trilinear(m_sd, ijk);
  }
  bool cast(const Vec3& from, const Vec3& dir, double& length) const {
    if (m_tree) {
      const RayHit h = m_tree->first_hit(from, dir);
      if (h.hit) length = h.t;
      return h.hit;
    }
    double a = 0, fa = signed_distance_at(from);
    if (fa > 0) return false;  // the atom is not inside
    for (double t = m_step; t <= m_reach; t += m_step) {
      const double ft = signed_distance_at(from + t * dir);
      if (ft > 0) {
        double b = t;
        for (int it = 0; it < kCastBisections; ++it) {
          const double m = 0.5 * (a + b);
          (signed_distance_at(from + m * dir) > 0 ? b : a) = m;
        }
        length = 0.5 * (a + b);
        return true;
      }
      a = t;
      fa = ft;
    }
    return false;
  }

 private:
  ImageF m_sd;
  std::unique_ptr<AabbTree> m_tree;
  double m_step = 1, m_reach = 1;
};

// A vector perpendicular to t, from the coordinate axis least aligned with it.
Vec3 any_perpendicular(const Vec3& t) {
  int axis;
  t.cwiseAbs().minCoeff(&axis);
  const Vec3 e = Vec3::Unit(axis);
  return (e - e.dot(t) * t).normalized();
}

// Tangents and parallel-transported reference vectors along a polyline (double reflection,
// Wang, Juettler, Zheng, Liu 2008: rotation-minimising frames).
void transport(const std::vector<Vec3>& pts, std::vector<Vec3>& tangent, std::vector<Vec3>& ref) {
  const size_t n = pts.size();
  tangent.resize(n);
  ref.resize(n);
  for (size_t k = 0; k < n; ++k) {
    const Vec3 d = pts[std::min(k + 1, n - 1)] - pts[k > 0 ? k - 1 : 0];
    tangent[k] = d.norm() > 0 ? Vec3(d.normalized()) : (k ? tangent[k - 1] : Vec3::UnitX());
  }
  ref[0] = any_perpendicular(tangent[0]);
  for (size_t k = 0; k + 1 < n; ++k) {
    const Vec3 v1 = pts[k + 1] - pts[k];
    const double c1 = v1.squaredNorm();
    if (c1 == 0) {
      ref[k + 1] = ref[k];
      continue;
    }
    const Vec3 rl = ref[k] - (2 / c1) * v1.dot(ref[k]) * v1;
    const Vec3 tl = tangent[k] - (2 / c1) * v1.dot(tangent[k]) * v1;
    const Vec3 v2 = tangent[k + 1] - tl;
    const double c2 = v2.squaredNorm();
    Vec3 r = c2 > 0 ? Vec3(rl - (2 / c2) * v2.dot(rl) * v2) : rl;
    r -= r.dot(tangent[k + 1]) * tangent[k + 1];
    ref[k + 1] = r.normalized();
  }
}

// Point, tangent, reference and radius at arc length s along a polyline.
struct Sample {
  Vec3 p, t, v;
  double r;
};

Sample sample_at(const SkeletonBranch& b, const std::vector<Vec3>& tan,
                 const std::vector<Vec3>& ref, double s) {
  double acc = 0;
  for (size_t k = 0; k + 1 < b.points.size(); ++k) {
    const double seg = (b.points[k + 1] - b.points[k]).norm();
    if (acc + seg >= s || k + 2 == b.points.size()) {
      const double a = seg > 0 ? std::clamp((s - acc) / seg, 0.0, 1.0) : 0.0;
      Sample out;
      out.p = (1 - a) * b.points[k] + a * b.points[k + 1];
      out.t = ((1 - a) * tan[k] + a * tan[k + 1]).normalized();
      Vec3 v = (1 - a) * ref[k] + a * ref[k + 1];
      v -= v.dot(out.t) * out.t;
      out.v = v.normalized();
      out.r = (1 - a) * b.radius[k] + a * b.radius[k + 1];
      return out;
    }
    acc += seg;
  }
  return {b.points.front(), tan.front(), ref.front(), b.radius.front()};
}

}  // namespace

namespace {

// Refuses a ball (its skeleton is its centre, a stub of a few voxels after trimming: no
// direction to shoot spokes across) and more atoms than the skeleton can hold.
void check_skeleton_holds(const MedialRep& rep, const MedialOptions& o) {
  const SkeletonGraph& g = rep.skeleton;
  if (g.branches.empty() || g.total_length() < rep.report.max_radius_mm)
    throw InputError("mask", "its skeleton is a single point (the organ is ball-shaped, " +
                                 std::to_string(g.total_length()) + " mm of skeleton for a " +
                                 std::to_string(rep.report.max_radius_mm) +
                                 " mm radius); medial atoms need an elongated organ");
  const int nodes = static_cast<int>(g.nodes.size());
  if (o.atoms < nodes)
    throw InputError(
        "--atoms " + std::to_string(o.atoms),
        "the skeleton has " + std::to_string(nodes) +
            " ends and junctions, which each need an atom; expected at least that many");
  const int most = max_atoms(g, rep.report.grid_mm);
  if (o.atoms > most) {
    char b[160];
    const int branches = static_cast<int>(g.branches.size());
    std::snprintf(b, sizeof b, "%d branch%s, %.1f mm at a %.2f mm grid", branches,
                  branches == 1 ? "" : "es", g.total_length(), rep.report.grid_mm);
    throw InputError("--atoms " + std::to_string(o.atoms),
                     "is more than the skeleton holds (" + std::string(b) +
                         ": one atom per grid step); expected " + std::to_string(nodes) + " to " +
                         std::to_string(most));
  }
}

// Segments per branch in proportion to length (largest remainder), so the spacing of the
// interior atoms is about even over the whole graph.
std::vector<int> segments_per_branch(const SkeletonGraph& g, int atoms) {
  const int B = static_cast<int>(g.branches.size());
  const int segments = atoms - static_cast<int>(g.nodes.size()) + B;
  const double total = g.total_length();
  std::vector<int> seg(B, 1);
  std::vector<std::pair<double, int>> remainder;
  int used = 0;
  for (int b = 0; b < B; ++b) {
    const double share = segments * g.branches[b].length() / total;
    seg[b] = std::max(1, static_cast<int>(std::floor(share)));
    used += seg[b];
    remainder.emplace_back(share - std::floor(share), b);
  }
  std::sort(remainder.begin(), remainder.end(), [](const auto& a, const auto& b) {
    return a.first > b.first || (a.first == b.first && a.second < b.second);
  });
  for (size_t k = 0; used < segments && k < remainder.size(); ++k, ++used)
    ++seg[remainder[k].second];
  for (int b = B - 1; used > segments && b >= 0; --b)
    if (seg[b] > 1) {
      --seg[b];
      --used;
    }
  return seg;
}

MedialAtom atom_at(const Sample& s, int branch, double arc) {
  MedialAtom a;
  a.position = s.p;
  a.radius = s.r;
  a.direction = s.t;
  a.reference = s.v;
  a.branch = branch;
  a.arc_mm = arc;
  return a;
}

// Node atoms first (one per end or junction), then each branch's interior atoms; a node takes
// its direction and reference from its longest branch.
void place_atoms(MedialRep& rep, const std::vector<int>& seg) {
  const SkeletonGraph& g = rep.skeleton;
  const int nodes = static_cast<int>(g.nodes.size());
  const std::vector<int> deg = g.degrees();
  std::vector<int> node_atom(nodes, -1);
  std::vector<double> longest(nodes, -1);
  for (int n = 0; n < nodes; ++n) {
    MedialAtom a;
    a.position = g.nodes[n];
    a.radius = g.node_radius[n];
    a.kind = deg[n] == 1 ? AtomKind::End : AtomKind::Junction;
    node_atom[n] = static_cast<int>(rep.atoms.size());
    rep.atoms.push_back(a);
  }
  for (int b = 0; b < static_cast<int>(g.branches.size()); ++b) {
    const SkeletonBranch& br = g.branches[b];
    std::vector<Vec3> tan, ref;
    transport(br.points, tan, ref);
    const double L = br.length();
    for (int end = 0; end < 2; ++end) {
      const int n = end == 0 ? br.from : br.to;
      if (L <= longest[n]) continue;
      longest[n] = L;
      MedialAtom& a = rep.atoms[node_atom[n]];
      const MedialAtom along = atom_at(sample_at(br, tan, ref, end == 0 ? 0.0 : L), b, end ? L : 0);
      a.direction = along.direction;
      a.reference = along.reference;
      a.branch = b;
      a.arc_mm = along.arc_mm;
    }
    int prev = node_atom[br.from];
    for (int k = 1; k < seg[b]; ++k) {
      const double s_arc = L * k / seg[b];
      const int id = static_cast<int>(rep.atoms.size());
      rep.atoms.push_back(atom_at(sample_at(br, tan, ref, s_arc), b, s_arc));
      rep.atom_edges.push_back({prev, id});
      prev = id;
    }
    rep.atom_edges.push_back({prev, node_atom[br.to]});
  }
}

// Spokes cast to the boundary; cap spokes fan out of end atoms toward their pole.
void cast_spokes(MedialRep& rep, const BoundaryCaster& caster, const MedialOptions& o) {
  for (MedialAtom& a : rep.atoms) {
    auto add = [&](const Vec3& dir, bool cap) {
      Spoke s;
      s.direction = dir.normalized();
      s.cap = cap;
      s.hit = caster.cast(a.position, s.direction, s.length);
      if (!s.hit) s.length = a.radius;
      s.boundary = a.position + s.length * s.direction;
      a.spokes.push_back(s);
    };
    for (const Vec3& d : spoke_directions(a.direction, a.reference, o.spokes, o.theta_deg))
      add(d, false);
    if (o.cap_spokes && a.kind == AtomKind::End) {
      // Outward: away from the branch, which leaves an end at arc 0 going forward.
      const Vec3 out = a.arc_mm > 0 ? a.direction : Vec3(-a.direction);
      for (double polar : kCapPolarDeg)
        for (const Vec3& d : spoke_directions(out, a.reference, std::max(3, o.spokes / 2), polar))
          add(d, true);
      add(out, true);
    }
  }
}

}  // namespace

MedialRep build_medial(const Mask& mask, const TriMesh* surface, const MedialOptions& o) {
  validate_medial_options(o);
  MedialRep rep;
  rep.skeleton = extract_skeleton(mask, o.skeleton, &rep.report);
  check_skeleton_holds(rep, o);
  place_atoms(rep, segments_per_branch(rep.skeleton, o.atoms));
  cast_spokes(rep, BoundaryCaster(mask, surface), o);
  return rep;
}

MedialMetrics measure_medial(const MedialRep& rep, const Mask& mask, const TriMesh& surface) {
  MedialMetrics m;
  const AabbTree tree(surface);
  m.atoms = static_cast<int>(rep.atoms.size());
  m.min_clearance_mm = 1e300;
  double gap_sum = 0;
  std::vector<Vec3> ends, ends_no_caps;
  for (const MedialAtom& a : rep.atoms) {
    // Clearance from the surface the spokes were cast to: negative when the atom lies outside
    // the organ's mask.
    const double side =
        sample_trilinear(mask, mask.geometry.lps_to_index(a.position)) >= 0.5 ? 1.0 : -1.0;
    m.min_clearance_mm =
        std::min(m.min_clearance_mm, side * tree.closest_point(a.position).distance);
    for (const Spoke& s : a.spokes) {
      ++m.spokes;
      m.cap_spokes += s.cap;
      m.missed_spokes += !s.hit;
      const double gap = tree.closest_point(s.boundary).distance;
      gap_sum += gap;
      m.max_spoke_gap_mm = std::max(m.max_spoke_gap_mm, gap);
      ends.push_back(s.boundary);
      if (!s.cap) ends_no_caps.push_back(s.boundary);
    }
  }
  m.mean_spoke_gap_mm = m.spokes ? gap_sum / m.spokes : 0;
  const double edge = measure_quality(surface).edge_mean;
  auto coverage = [&](const std::vector<Vec3>& pts) {
    int near = 0;
    for (const Vec3& v : surface.vertices) {
      double best = 1e300;
      for (const Vec3& p : pts) best = std::min(best, (p - v).squaredNorm());
      near += best <= edge * edge;
    }
    return surface.vertices.empty() ? 0.0 : static_cast<double>(near) / surface.vertices.size();
  };
  m.coverage = coverage(ends);
  m.coverage_without_caps = coverage(ends_no_caps);
  return m;
}

}  // namespace medspring
