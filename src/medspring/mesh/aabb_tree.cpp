#include "medspring/mesh/aabb_tree.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace medspring {

Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

AabbTree::AabbTree(const TriMesh& mesh) : m_mesh(mesh) {
  const int nf = mesh.num_faces();
  m_order.resize(nf);
  std::iota(m_order.begin(), m_order.end(), 0);
  std::vector<Vec3> centroids(nf);
  for (int f = 0; f < nf; ++f) {
    const Face& t = mesh.faces[f];
    centroids[f] = (mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]) / 3.0;
  }
  m_nodes.reserve(2 * static_cast<size_t>(nf) / 4 + 2);
  if (nf > 0) build(0, nf, centroids);
}

int AabbTree::build(int begin, int end, std::vector<Vec3>& centroids) {
  const int id = static_cast<int>(m_nodes.size());
  m_nodes.push_back({});
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::max()), hi = -lo;
  Vec3 clo = lo, chi = hi;
  for (int i = begin; i < end; ++i) {
    const Face& t = m_mesh.faces[m_order[i]];
    for (int v : t) {
      lo = lo.cwiseMin(m_mesh.vertices[v]);
      hi = hi.cwiseMax(m_mesh.vertices[v]);
    }
    clo = clo.cwiseMin(centroids[m_order[i]]);
    chi = chi.cwiseMax(centroids[m_order[i]]);
  }
  m_nodes[id].lo = lo;
  m_nodes[id].hi = hi;
  if (end - begin <= 4) {
    m_nodes[id].begin = begin;
    m_nodes[id].end = end;
    return id;
  }
  // Split at the median centroid along the widest axis.
  int axis = 0;
  (chi - clo).maxCoeff(&axis);
  const int mid = (begin + end) / 2;
  std::nth_element(m_order.begin() + begin, m_order.begin() + mid, m_order.begin() + end,
                   [&](int a, int b) { return centroids[a][axis] < centroids[b][axis]; });
  const int left = build(begin, mid, centroids);
  const int right = build(mid, end, centroids);
  m_nodes[id].left = left;
  m_nodes[id].right = right;
  return id;
}

namespace {

double box_distance2(const Vec3& p, const Vec3& lo, const Vec3& hi) {
  const Vec3 d = (lo - p).cwiseMax(Vec3::Zero()).cwiseMax(p - hi);
  return d.squaredNorm();
}

// Slab test: the entry parameter of the ray into the box, or +inf.
double box_entry(const Vec3& o, const Vec3& inv, const Vec3& lo, const Vec3& hi, double t_max) {
  double t0 = 0, t1 = t_max;
  for (int a = 0; a < 3; ++a) {
    double ta = (lo[a] - o[a]) * inv[a], tb = (hi[a] - o[a]) * inv[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return std::numeric_limits<double>::infinity();
  }
  return t0;
}

}  // namespace

ClosestPoint AabbTree::closest_point(const Vec3& p) const {
  ClosestPoint best;
  best.distance = std::numeric_limits<double>::infinity();
  if (m_nodes.empty()) return best;
  double best2 = best.distance;
  std::vector<int> stack = {0};
  while (!stack.empty()) {
    const Node& n = m_nodes[stack.back()];
    stack.pop_back();
    if (box_distance2(p, n.lo, n.hi) >= best2) continue;
    if (n.left < 0) {
      for (int i = n.begin; i < n.end; ++i) {
        const Face& t = m_mesh.faces[m_order[i]];
        const Vec3 q = closest_point_on_triangle(p, m_mesh.vertices[t[0]], m_mesh.vertices[t[1]],
                                                 m_mesh.vertices[t[2]]);
        const double d2 = (q - p).squaredNorm();
        if (d2 < best2) {
          best2 = d2;
          best.point = q;
          best.face = m_order[i];
        }
      }
      continue;
    }
    // Visit the nearer child first so the bound tightens early.
    const double dl = box_distance2(p, m_nodes[n.left].lo, m_nodes[n.left].hi);
    const double dr = box_distance2(p, m_nodes[n.right].lo, m_nodes[n.right].hi);
    if (dl < dr) {
      stack.push_back(n.right);
      stack.push_back(n.left);
    } else {
      stack.push_back(n.left);
      stack.push_back(n.right);
    }
  }
  best.distance = std::sqrt(best2);
  return best;
}

RayHit AabbTree::first_hit(const Vec3& origin, const Vec3& dir_in, double t_min) const {
  RayHit best;
  const double len = dir_in.norm();
  if (m_nodes.empty() || len == 0) return best;
  const Vec3 dir = dir_in / len;
  const Vec3 inv(1.0 / dir.x(), 1.0 / dir.y(), 1.0 / dir.z());
  double t_best = std::numeric_limits<double>::infinity();
  std::vector<int> stack = {0};
  while (!stack.empty()) {
    const Node& n = m_nodes[stack.back()];
    stack.pop_back();
    if (box_entry(origin, inv, n.lo, n.hi, t_best) == std::numeric_limits<double>::infinity())
      continue;
    if (n.left >= 0) {
      stack.push_back(n.left);
      stack.push_back(n.right);
      continue;
    }
    for (int i = n.begin; i < n.end; ++i) {
      const Face& t = m_mesh.faces[m_order[i]];
      const Vec3 &a = m_mesh.vertices[t[0]], &b = m_mesh.vertices[t[1]], &c = m_mesh.vertices[t[2]];
      // Möller–Trumbore.
      const Vec3 e1 = b - a, e2 = c - a, h = dir.cross(e2);
      const double det = e1.dot(h);
      if (std::abs(det) < 1e-14 * e1.norm() * e2.norm()) continue;
      const double f = 1.0 / det;
      const Vec3 s = origin - a;
      // A hair of tolerance: a ray through a shared edge or vertex must not slip between faces.
      constexpr double kEps = 1e-10;
      const double u = f * s.dot(h);
      if (u < -kEps || u > 1 + kEps) continue;
      const Vec3 q = s.cross(e1);
      const double v = f * dir.dot(q);
      if (v < -kEps || u + v > 1 + kEps) continue;
      const double tt = f * e2.dot(q);
      if (tt > t_min && tt < t_best) {
        t_best = tt;
        best.hit = true;
        best.t = tt;
        best.face = m_order[i];
        best.point = origin + tt * dir;
      }
    }
  }
  return best;
}

}  // namespace medspring
