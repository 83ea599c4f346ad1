#include "medspring/mesh/self_intersection.hpp"

#include <algorithm>
#include <cmath>

#include "medspring/core/error.hpp"

namespace medspring {

bool segment_hits_triangle(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b,
                           const Vec3& c, double* t_out) {
  // Möller–Trumbore on the segment direction, with tolerances relative to the triangle size.
  const Vec3 d = q - p;
  const Vec3 e1 = b - a, e2 = c - a;
  const Vec3 h = d.cross(e2);
  const double det = e1.dot(h);
  const double scale = e1.norm() * e2.norm() * d.norm();
  if (std::abs(det) <= 1e-12 * scale) return false;  // parallel or degenerate
  const double inv = 1.0 / det;
  const Vec3 s = p - a;
  const double u = inv * s.dot(h);
  if (u < 0 || u > 1) return false;
  const Vec3 qv = s.cross(e1);
  const double v = inv * d.dot(qv);
  if (v < 0 || u + v > 1) return false;
  const double t = inv * e2.dot(qv);
  if (t < 0 || t > 1) return false;
  if (t_out) *t_out = t;
  return true;
}

namespace {

// True when all vertices of Y not shared with X lie strictly on one side of X's plane: then
// the faces cannot cross (the cheap test that rejects almost every pair).
bool separated_by_plane(const std::vector<Vec3>& V, const Face& X, const Face& Y) {
  const Vec3& a = V[X[0]];
  const Vec3 n = (V[X[1]] - a).cross(V[X[2]] - a);
  const double scale = n.norm();
  if (scale == 0) return false;
  int above = 0, below = 0;
  for (int v : Y) {
    if (v == X[0] || v == X[1] || v == X[2]) continue;
    const double d = n.dot(V[v] - a);
    if (d > 1e-12 * scale)
      ++above;
    else if (d < -1e-12 * scale)
      ++below;
    else
      return false;  // on the plane: decide by the full test
  }
  return above == 0 || below == 0;
}

// True when direction d points strictly inside the angle between w1 and w2 (taken in their
// plane, less than a half turn).
bool inside_angle(const Vec3& w1, const Vec3& w2, const Vec3& d) {
  const Vec3 n = w1.normalized().cross(w2.normalized());
  const Vec3 u = d.normalized();
  constexpr double kMargin = 1e-12;  // a direction along a side touches, it does not cross
  return w1.normalized().cross(u).dot(n) > kMargin && u.cross(w2.normalized()).dot(n) > kMargin;
}

// Faces X and Y sharing only vertex X[sx] == Y[sy] (call it s). Their common points other
// than s lie on the segment where Y cuts X's plane, which starts at s; so they cross exactly
// when that cut leaves s in a direction inside X's angle at s. Decided from the direction,
// not by hitting edges against faces: near s that is rounding (a segment from the other
// face's own vertex), and it found crossings between neighbours that only touch.
bool cross_at_shared_vertex(const std::vector<Vec3>& V, const Face& X, int sx, const Face& Y,
                            int sy) {
  const Vec3& s = V[X[sx]];
  const Vec3 x1 = V[X[(sx + 1) % 3]] - s, x2 = V[X[(sx + 2) % 3]] - s;
  const Vec3 y1 = V[Y[(sy + 1) % 3]] - s, y2 = V[Y[(sy + 2) % 3]] - s;
  const Vec3 n = x1.cross(x2);
  if (n.squaredNorm() == 0 || y1.cross(y2).squaredNorm() == 0) return false;  // degenerate
  const double h1 = n.normalized().dot(y1), h2 = n.normalized().dot(y2);
  constexpr double kFlat = 1e-12;  // heights off X's plane below this share of Y's size
  const double flat = kFlat * std::max(y1.norm(), y2.norm());
  if (std::abs(h1) <= flat && std::abs(h2) <= flat) {
    // In one plane: they overlap where either angle reaches into the other.
    const Vec3 ym = y1.normalized() + y2.normalized(), xm = x1.normalized() + x2.normalized();
    return inside_angle(x1, x2, y1) || inside_angle(x1, x2, y2) || inside_angle(x1, x2, ym) ||
           inside_angle(y1, y2, x1) || inside_angle(y1, y2, x2) || inside_angle(y1, y2, xm);
  }
  if ((h1 > flat && h2 > flat) || (h1 < -flat && h2 < -flat)) return false;  // one side
  const Vec3 cut = std::abs(h1) <= flat   ? y1
                   : std::abs(h2) <= flat ? y2
                                          : Vec3(y1 + (y2 - y1) * (h1 / (h1 - h2)));
  return inside_angle(x1, x2, cut);
}

bool faces_intersect(const TriMesh& mesh, const Face& A, const Face& B) {
  const auto& V = mesh.vertices;
  int shared = 0, sa = -1, sb = -1;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (A[i] == B[j]) {
        ++shared;
        sa = i;
        sb = j;
      }
  // Neighbours across an edge are decided by the fold alone: the plane test always separates
  // them (one vertex each off the other's plane), however flat they lie on each other.
  if (shared != 2 && (separated_by_plane(V, A, B) || separated_by_plane(V, B, A))) return false;
  if (shared == 0) {
    for (int k = 0; k < 3; ++k) {
      if (segment_hits_triangle(V[A[k]], V[A[(k + 1) % 3]], V[B[0]], V[B[1]], V[B[2]])) return true;
      if (segment_hits_triangle(V[B[k]], V[B[(k + 1) % 3]], V[A[0]], V[A[1]], V[A[2]])) return true;
    }
    return false;
  }
  if (shared == 1) return cross_at_shared_vertex(V, A, sa, B, sb);
  if (shared == 2) {
    // Neighbours across an edge intersect only when folded flat onto each other; within a
    // quarter of a degree of that (a fin) they count as folded: rounding decides the rest.
    constexpr double kFolded = -0.99999;  // the cosine between their normals
    const Vec3 na = (V[A[1]] - V[A[0]]).cross(V[A[2]] - V[A[0]]);
    const Vec3 nb = (V[B[1]] - V[B[0]]).cross(V[B[2]] - V[B[0]]);
    const double denom = na.norm() * nb.norm();
    return denom > 0 && na.dot(nb) < kFolded * denom;
  }
  return false;  // the same face twice
}

}  // namespace

std::vector<std::pair<int, int>> find_self_intersections(const TriMesh& mesh, int max_pairs) {
  std::vector<std::pair<int, int>> hits;
  const int nf = mesh.num_faces();
  if (nf < 2) return hits;
  std::vector<Vec3> lo(nf), hi(nf);
  double extent = 0;
  Vec3 glo = Vec3::Constant(1e300), ghi = Vec3::Constant(-1e300);
  for (const Vec3& p : mesh.vertices)
    MEDSPRING_ASSERT(p.allFinite(), "self-intersection test on a mesh with non-finite vertices");
  for (int f = 0; f < nf; ++f) {
    const Face& t = mesh.faces[f];
    lo[f] = mesh.vertices[t[0]].cwiseMin(mesh.vertices[t[1]]).cwiseMin(mesh.vertices[t[2]]);
    hi[f] = mesh.vertices[t[0]].cwiseMax(mesh.vertices[t[1]]).cwiseMax(mesh.vertices[t[2]]);
    extent += (hi[f] - lo[f]).maxCoeff();
    glo = glo.cwiseMin(lo[f]);
    ghi = ghi.cwiseMax(hi[f]);
  }
  // A dense grid of cells about one face across (coarsened if it would be huge), filled by a
  // counting sort: linear time and deterministic.
  double cell = std::max(extent / nf, 1e-9 * std::max(1.0, (ghi - glo).norm()));
  Vec3i dims;
  for (int grow = 0;; ++grow) {
    for (int a = 0; a < 3; ++a)
      dims[a] = static_cast<int>(std::floor((ghi[a] - glo[a]) / cell)) + 1;
    if (static_cast<double>(dims.x()) * dims.y() * dims.z() <= 4.0 * nf + 1000) break;
    cell *= 1.5;
  }
  auto cell_of = [&](const Vec3& p) {
    Vec3i c;
    for (int a = 0; a < 3; ++a)
      c[a] = std::clamp(static_cast<int>(std::floor((p[a] - glo[a]) / cell)), 0, dims[a] - 1);
    return c;
  };
  auto index = [&](int i, int j, int k) {
    return (static_cast<size_t>(k) * dims.y() + j) * dims.x() + i;
  };
  std::vector<Vec3i> cell_lo(nf), cell_hi(nf);
  std::vector<int> start(static_cast<size_t>(dims.x()) * dims.y() * dims.z() + 1, 0);
  for (int f = 0; f < nf; ++f) {
    cell_lo[f] = cell_of(lo[f]);
    cell_hi[f] = cell_of(hi[f]);
    for (int k = cell_lo[f].z(); k <= cell_hi[f].z(); ++k)
      for (int j = cell_lo[f].y(); j <= cell_hi[f].y(); ++j)
        for (int i = cell_lo[f].x(); i <= cell_hi[f].x(); ++i) ++start[index(i, j, k) + 1];
  }
  for (size_t c = 1; c < start.size(); ++c) start[c] += start[c - 1];
  std::vector<int> members(start.back());
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (int f = 0; f < nf; ++f)
    for (int k = cell_lo[f].z(); k <= cell_hi[f].z(); ++k)
      for (int j = cell_lo[f].y(); j <= cell_hi[f].y(); ++j)
        for (int i = cell_lo[f].x(); i <= cell_hi[f].x(); ++i) members[fill[index(i, j, k)]++] = f;
  // Each face tests the higher-numbered faces sharing a cell once; `seen` dedupes across cells.
  std::vector<int> seen(nf, -1);
  for (int f = 0; f < nf; ++f) {
    for (int k = cell_lo[f].z(); k <= cell_hi[f].z(); ++k)
      for (int j = cell_lo[f].y(); j <= cell_hi[f].y(); ++j)
        for (int i = cell_lo[f].x(); i <= cell_hi[f].x(); ++i) {
          const size_t c = index(i, j, k);
          for (int m = start[c]; m < start[c + 1]; ++m) {
            const int g = members[m];
            if (g <= f || seen[g] == f) continue;
            seen[g] = f;
            if ((lo[f].array() > hi[g].array()).any() || (lo[g].array() > hi[f].array()).any())
              continue;
            if (faces_intersect(mesh, mesh.faces[f], mesh.faces[g])) {
              hits.emplace_back(f, g);
              if (max_pairs >= 0 && static_cast<int>(hits.size()) >= max_pairs) return hits;
            }
          }
        }
  }
  std::sort(hits.begin(), hits.end());
  return hits;
}

}  // namespace medspring
