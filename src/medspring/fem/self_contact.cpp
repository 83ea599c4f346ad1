#include "medspring/fem/self_contact.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include <Eigen/Eigenvalues>

namespace medspring {

namespace {

constexpr double kSkinOfEdge = 0.1;    // the skin at most a tenth of an edge: a thin layer
constexpr double kSkinOfGap = 0.5;     // and half the narrowest gap at rest: untouched at rest
constexpr double kSearchEdges = 3;     // pairs are looked for this far apart (a Newton step moves
                                       // no point further than half of it)
constexpr double kRoom = 0.9;          // of the room a step may use
constexpr double kHessianStep = 1e-4;  // of the distance: the differences' step, far below the
                                       // scale on which the closest point's region changes

Vec3 point(const Eigen::VectorXd& x, int i) {
  return x.segment<3>(3 * i);
}

// The closest point of triangle (a, b, c) to p, as barycentric weights (Ericson 2005, 5.1.5).
std::array<double, 3> closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b,
                                          const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {1, 0, 0};
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {0, 1, 0};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return {1 - v, v, 0};
  }
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {0, 0, 1};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return {1 - w, 0, w};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {0, 1 - w, w};
  }
  const double denom = 1 / (va + vb + vc), v = vb * denom, w = vc * denom;
  return {1 - v - w, v, w};
}

// IPC's barrier b(d) = -k (d - h)^2 ln(d / h) on 0 < d < h, and its first two derivatives.
struct Barrier {
  double energy = 0, slope = 0, curvature = 0;
};
Barrier barrier(double k, double h, double d) {
  if (d >= h) return {};
  if (!(d > 0)) return {std::numeric_limits<double>::infinity(), 0, 0};
  const double l = std::log(d / h), e = d - h;
  return {-k * e * e * l, -k * (2 * e * l + e * e / d), -k * (2 * l + 4 * e / d - e * e / (d * d))};
}

}  // namespace

SelfContact::SelfContact(const SelfContactSurface& surface, const Eigen::VectorXd& rest,
                         double stiffness)
    : m_faces(surface.faces), m_k(stiffness) {
  const int n = static_cast<int>(rest.size() / 3);
  std::vector<std::set<int>> ring(n);
  double edge = 0;
  for (const Face& f : m_faces)
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      ring[a].insert(b);
      ring[b].insert(a);
      edge += (point(rest, a) - point(rest, b)).norm();
    }
  edge /= std::max<size_t>(1, 3 * m_faces.size());
  m_near.assign(n, {});
  for (int p = 0; p < n; ++p) {
    if (ring[p].empty()) continue;
    m_points.push_back(p);
    std::set<int> near = {p};
    for (int a : ring[p]) {
      near.insert(a);
      near.insert(ring[a].begin(), ring[a].end());
    }
    m_near[p].assign(near.begin(), near.end());
  }
  m_search = kSearchEdges * edge;
  double gap = std::numeric_limits<double>::infinity();
  for (const Pair& pair : candidates(rest)) gap = std::min(gap, touch(rest, pair).r.norm());
  m_skin = std::min(kSkinOfEdge * edge, kSkinOfGap * gap);
}

SelfContact::Touch SelfContact::touch(const Eigen::VectorXd& x, const Pair& pair) const {
  const Face& f = m_faces[pair.face];
  Touch t;
  const Vec3 p = point(x, pair.point);
  t.w = closest_on_triangle(p, point(x, f[0]), point(x, f[1]), point(x, f[2]));
  t.r = p - (t.w[0] * point(x, f[0]) + t.w[1] * point(x, f[1]) + t.w[2] * point(x, f[2]));
  return t;
}

std::vector<SelfContact::Pair> SelfContact::candidates(const Eigen::VectorXd& x) const {
  // Faces into a grid of cells one search distance across, by their boxes grown by it.
  std::map<std::array<long, 3>, std::vector<int>> grid;
  const auto cell = [&](const Vec3& v) {
    return std::array<long, 3>{static_cast<long>(std::floor(v.x() / m_search)),
                               static_cast<long>(std::floor(v.y() / m_search)),
                               static_cast<long>(std::floor(v.z() / m_search))};
  };
  for (size_t f = 0; f < m_faces.size(); ++f) {
    Vec3 lo = point(x, m_faces[f][0]), hi = lo;
    for (int k = 1; k < 3; ++k) {
      lo = lo.cwiseMin(point(x, m_faces[f][k]));
      hi = hi.cwiseMax(point(x, m_faces[f][k]));
    }
    const auto a = cell(lo - Vec3::Constant(m_search)), b = cell(hi + Vec3::Constant(m_search));
    for (long i = a[0]; i <= b[0]; ++i)
      for (long j = a[1]; j <= b[1]; ++j)
        for (long k = a[2]; k <= b[2]; ++k) grid[{i, j, k}].push_back(static_cast<int>(f));
  }
  std::vector<Pair> out;
  for (int p : m_points) {
    const auto it = grid.find(cell(point(x, p)));
    if (it == grid.end()) continue;
    for (int f : it->second) {
      const Face& face = m_faces[f];
      const bool near = std::any_of(face.begin(), face.end(), [&](int v) {
        return std::binary_search(m_near[p].begin(), m_near[p].end(), v);
      });
      if (!near && touch(x, {p, f}).r.norm() < m_search) out.push_back({p, f});
    }
  }
  return out;
}

void SelfContact::find_pairs(const Eigen::VectorXd& x) {
  m_pairs = candidates(x);
}

double SelfContact::energy(const Eigen::VectorXd& x) const {
  double e = 0;
  for (const Pair& pair : m_pairs) e += barrier(m_k, m_skin, touch(x, pair).r.norm()).energy;
  return e;
}

namespace {

using Vec12 = Eigen::Matrix<double, 12, 1>;
using Mat12 = Eigen::Matrix<double, 12, 12>;

// The gradient of a point's distance to a triangle over (p, a, b, c), and the distance.
Vec12 distance_gradient(const Vec12& y, double& d) {
  const Vec3 p = y.segment<3>(0), a = y.segment<3>(3), b = y.segment<3>(6), c = y.segment<3>(9);
  const std::array<double, 3> w = closest_on_triangle(p, a, b, c);
  const Vec3 r = p - (w[0] * a + w[1] * b + w[2] * c);
  d = r.norm();
  const Vec3 n = d > 0 ? Vec3(r / d) : Vec3::UnitZ();
  Vec12 g;
  g << n, -w[0] * n, -w[1] * n, -w[2] * n;
  return g;
}

// The distance's Hessian by central differences of its exact gradient, symmetrized: the
// closest point's move and the face's turning included.
Mat12 distance_hessian(const Vec12& y, double d) {
  const double step = kHessianStep * d;
  Mat12 h;
  for (int k = 0; k < 12; ++k) {
    Vec12 yp = y, ym = y;
    yp[k] += step;
    ym[k] -= step;
    double unused;
    h.col(k) = (distance_gradient(yp, unused) - distance_gradient(ym, unused)) / (2 * step);
  }
  return 0.5 * (h + h.transpose());
}

}  // namespace

int SelfContact::add(const Eigen::VectorXd& x, Eigen::VectorXd& g,
                     std::vector<Eigen::Triplet<double>>* h,
                     std::vector<Eigen::Triplet<double>>* transverse) const {
  int pressed = 0;
  for (const Pair& pair : m_pairs) {
    const Face& f = m_faces[pair.face];
    const std::array<int, 4> node = {pair.point, f[0], f[1], f[2]};
    Vec12 y;
    for (int j = 0; j < 4; ++j) y.segment<3>(3 * j) = point(x, node[j]);
    double d = 0;
    const Vec12 dd = distance_gradient(y, d);
    if (!(d < m_skin)) continue;
    ++pressed;
    const Barrier b = barrier(m_k, m_skin, d);
    for (int j = 0; j < 4; ++j) g.segment<3>(3 * node[j]) += b.slope * dd.segment<3>(3 * j);
    if (!h) continue;
    const Mat12 full = b.curvature * dd * dd.transpose() + b.slope * distance_hessian(y, d);
    const Eigen::SelfAdjointEigenSolver<Mat12> eig(full);
    const Mat12 convex = eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).asDiagonal() *
                         eig.eigenvectors().transpose();
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j)
        for (int a = 0; a < 3; ++a)
          for (int c = 0; c < 3; ++c) {
            const int row = 3 * i + a, col = 3 * j + c;
            h->emplace_back(3 * node[i] + a, 3 * node[j] + c, convex(row, col));
            if (transverse)
              transverse->emplace_back(3 * node[i] + a, 3 * node[j] + c,
                                       full(row, col) - convex(row, col));
          }
  }
  return pressed;
}

double SelfContact::safe_step(const Eigen::VectorXd& x, const Eigen::VectorXd& dx) const {
  // Moves relative to the surface's mean move: a pair beyond the search distance closes at
  // most by twice the largest of them, one found at x by its point's largest move relative to
  // a corner (the distance to a triangle moves no faster).
  Vec3 mean = Vec3::Zero();
  for (int p : m_points) mean += dx.segment<3>(3 * p);
  mean /= std::max<size_t>(1, m_points.size());
  double alpha = 1, farthest = 0;
  for (int p : m_points) farthest = std::max(farthest, (dx.segment<3>(3 * p) - mean).norm());
  if (farthest > 0) alpha = std::min(alpha, kRoom * m_search / (2 * farthest));
  for (const Pair& pair : m_pairs) {
    const Face& f = m_faces[pair.face];
    const Vec3 dp = dx.segment<3>(3 * pair.point);
    const double move =
        std::max({(dp - dx.segment<3>(3 * f[0])).norm(), (dp - dx.segment<3>(3 * f[1])).norm(),
                  (dp - dx.segment<3>(3 * f[2])).norm()});
    if (move > 0) alpha = std::min(alpha, kRoom * touch(x, pair).r.norm() / move);
  }
  return alpha;
}

}  // namespace medspring
