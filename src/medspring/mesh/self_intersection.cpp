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

bool faces_intersect(const TriMesh& mesh, const Face& A, const Face& B) {
  const auto& V = mesh.vertices;
  if (separated_by_plane(V, A, B) || separated_by_plane(V, B, A)) return false;
  int shared = 0, sa = -1, sb = -1;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (A[i] == B[j]) {
        ++shared;
        sa = i;
        sb = j;
      }
  if (shared == 0) {
    for (int k = 0; k < 3; ++k) {
      if (segment_hits_triangle(V[A[k]], V[A[(k + 1) % 3]], V[B[0]], V[B[1]], V[B[2]])) return true;
      if (segment_hits_triangle(V[B[k]], V[B[(k + 1) % 3]], V[A[0]], V[A[1]], V[A[2]])) return true;
    }
    return false;
  }
  if (shared == 1) {
    // Edges leaving the shared vertex may only meet the other face at that vertex.
    const double eps = 1e-9;
    auto crosses_from = [&](const Face& X, int sx, const Face& Y) {
      const Vec3& s = V[X[sx]];
      for (int k = 1; k <= 2; ++k) {
        double t = 0;
        if (segment_hits_triangle(s, V[X[(sx + k) % 3]], V[Y[0]], V[Y[1]], V[Y[2]], &t) && t > eps)
          return true;
      }
      // The opposite edge must not cross the other face at all.
      return segment_hits_triangle(V[X[(sx + 1) % 3]], V[X[(sx + 2) % 3]], V[Y[0]], V[Y[1]],
                                   V[Y[2]]);
    };
    return crosses_from(A, sa, B) || crosses_from(B, sb, A);
  }
  if (shared == 2) {
    // Neighbours across an edge intersect only when folded flat onto each other.
    const Vec3 na = (V[A[1]] - V[A[0]]).cross(V[A[2]] - V[A[0]]);
    const Vec3 nb = (V[B[1]] - V[B[0]]).cross(V[B[2]] - V[B[0]]);
    const double denom = na.norm() * nb.norm();
    return denom > 0 && na.dot(nb) < -0.99999 * denom;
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
