#include "medspring/fem/self_contact.hpp"

#include "medspring/mesh/self_intersection.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <unordered_map>

namespace medspring {

namespace {

constexpr double kSkinOfEdge = 0.1;    // the skin at most a tenth of an edge: a thin layer
constexpr double kSkinOfGap = 0.5;     // and half the narrowest gap at rest: untouched at rest
constexpr double kCellEdges = 2;       // the broad phase's cells, in mean edges
constexpr double kSearchEdges = 3;     // pairs are kept this far apart: those a step can close
constexpr double kRoom = 0.9;          // of the room a step may use
constexpr double kHessianStep = 1e-4;  // of the distance: the differences' step, far below the
                                       // scale on which the closest points' regions change

using Vec12 = Eigen::Matrix<double, 12, 1>;
using Mat12 = Eigen::Matrix<double, 12, 12>;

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

// The closest points of segments p0 p1 and q0 q1, as parameters (s on p, t on q; Ericson
// 2005, 5.1.9; parallel segments take s = 0).
std::array<double, 2> closest_on_segments(const Vec3& p0, const Vec3& p1, const Vec3& q0,
                                          const Vec3& q1) {
  const Vec3 d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  const double c = d1.dot(r), b = d1.dot(d2), denom = a * e - b * b;
  double s = denom > 1e-14 * a * e ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
  double t = (b * s + f) / e;
  if (t < 0) {
    t = 0;
    s = std::clamp(-c / a, 0.0, 1.0);
  } else if (t > 1) {
    t = 1;
    s = std::clamp((b - c) / a, 0.0, 1.0);
  }
  return {s, t};
}

// A pair's four points: a point and a triangle's corners, or two edges' ends.
// The distance's gradient over the four points (12), the coefficients c_j with which they make
// the vector between the closest points (r = sum c_j y_j), and the distance.
Vec12 distance_gradient(bool edges, const Vec12& y, double& d) {
  std::array<Vec3, 4> v;
  for (int j = 0; j < 4; ++j) v[j] = y.segment<3>(3 * j);
  std::array<double, 4> c;
  if (edges) {
    const auto [s, t] = closest_on_segments(v[0], v[1], v[2], v[3]);
    c = {1 - s, s, -(1 - t), -t};
  } else {
    const auto w = closest_on_triangle(v[0], v[1], v[2], v[3]);
    c = {1, -w[0], -w[1], -w[2]};
  }
  Vec3 r = Vec3::Zero();
  for (int j = 0; j < 4; ++j) r += c[j] * v[j];
  d = r.norm();
  const Vec3 n = d > 0 ? Vec3(r / d) : Vec3::UnitZ();
  Vec12 g;
  for (int j = 0; j < 4; ++j) g.segment<3>(3 * j) = c[j] * n;
  return g;
}

// The distance's Hessian by central differences of its exact gradient, symmetrized: the
// closest points' moves and the face's turning included.
Mat12 distance_hessian(bool edges, const Vec12& y, double d) {
  const double step = kHessianStep * d;
  Mat12 h;
  for (int k = 0; k < 12; ++k) {
    Vec12 yp = y, ym = y;
    yp[k] += step;
    ym[k] -= step;
    double unused;
    h.col(k) =
        (distance_gradient(edges, yp, unused) - distance_gradient(edges, ym, unused)) / (2 * step);
  }
  return 0.5 * (h + h.transpose());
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

struct CellHash {
  size_t operator()(const std::array<long, 3>& c) const {
    return static_cast<size_t>(c[0] * 73856093L ^ c[1] * 19349663L ^ c[2] * 83492791L);
  }
};
using Grid = std::unordered_map<std::array<long, 3>, std::vector<int>, CellHash>;

// The box of an item's corners at x and at x + dx (dx empty: at x alone), grown by `grow`.
template <class Item>
void swept_box(const Item& item, const Eigen::VectorXd& x, const Eigen::VectorXd& dx, double grow,
               Vec3& lo, Vec3& hi) {
  lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  hi = -lo;
  for (int v : item) {
    lo = lo.cwiseMin(point(x, v));
    hi = hi.cwiseMax(point(x, v));
    if (dx.size()) {
      lo = lo.cwiseMin(point(x, v) + dx.segment<3>(3 * v));
      hi = hi.cwiseMax(point(x, v) + dx.segment<3>(3 * v));
    }
  }
  lo -= Vec3::Constant(grow);
  hi += Vec3::Constant(grow);
}

// Items (faces or edges) into a grid of cells `cell` across, by their swept boxes.
template <class Items>
Grid grid_of(const Items& items, const Eigen::VectorXd& x, const Eigen::VectorXd& dx, double cell,
             double grow) {
  Grid grid;
  for (size_t i = 0; i < items.size(); ++i) {
    Vec3 lo, hi;
    swept_box(items[i], x, dx, grow, lo, hi);
    for (long a = std::floor(lo.x() / cell); a <= std::floor(hi.x() / cell); ++a)
      for (long b = std::floor(lo.y() / cell); b <= std::floor(hi.y() / cell); ++b)
        for (long c = std::floor(lo.z() / cell); c <= std::floor(hi.z() / cell); ++c)
          grid[{a, b, c}].push_back(static_cast<int>(i));
  }
  return grid;
}

bool boxes_meet(const Vec3& lo, const Vec3& hi, const Vec3& lo2, const Vec3& hi2) {
  return (lo.array() <= hi2.array()).all() && (lo2.array() <= hi.array()).all();
}

}  // namespace

SelfContact::SelfContact(const SelfContactSurface& surface, const Eigen::VectorXd& rest,
                         double stiffness)
    : m_faces(surface.faces), m_k(stiffness) {
  std::set<std::pair<int, int>> edges;
  std::set<int> points;
  double edge = 0;
  for (const Face& f : m_faces)
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      points.insert(a);
      if (edges.insert(std::minmax(a, b)).second) edge += (point(rest, a) - point(rest, b)).norm();
    }
  edge /= std::max<size_t>(1, edges.size());
  for (const auto& [a, b] : edges) m_edges.push_back({a, b});
  m_points.assign(points.begin(), points.end());
  m_cell = kCellEdges * edge;
  m_search = kSearchEdges * edge;
  // The narrowest gap at rest among the pairs within an edge of each other.
  double gap = std::numeric_limits<double>::infinity();
  for (const Pair& pair : candidates(rest, Eigen::VectorXd(), edge))
    gap = std::min(gap, distance(rest, pair));
  m_skin = std::min(kSkinOfEdge * edge, kSkinOfGap * gap);
}

std::array<int, 4> SelfContact::nodes(const Pair& pair) const {
  if (pair.edges) {
    const Edge &e = m_edges[pair.a], &f = m_edges[pair.b];
    return {e[0], e[1], f[0], f[1]};
  }
  const Face& f = m_faces[pair.b];
  return {pair.a, f[0], f[1], f[2]};
}

double SelfContact::distance(const Eigen::VectorXd& x, const Pair& pair) const {
  const std::array<int, 4> v = nodes(pair);
  if (pair.edges) {
    const auto [s, t] =
        closest_on_segments(point(x, v[0]), point(x, v[1]), point(x, v[2]), point(x, v[3]));
    return ((1 - s) * point(x, v[0]) + s * point(x, v[1]) - (1 - t) * point(x, v[2]) -
            t * point(x, v[3]))
        .norm();
  }
  const auto w =
      closest_on_triangle(point(x, v[0]), point(x, v[1]), point(x, v[2]), point(x, v[3]));
  return (point(x, v[0]) - w[0] * point(x, v[1]) - w[1] * point(x, v[2]) - w[2] * point(x, v[3]))
      .norm();
}

std::vector<SelfContact::Pair> SelfContact::candidates(const Eigen::VectorXd& x,
                                                       const Eigen::VectorXd& dx,
                                                       double grow) const {
  std::vector<Pair> out;
  const auto visit = [&](const auto& items, const auto& probes, bool edges) {
    // Each probe (a point or an edge) against the items (faces or edges) whose swept boxes
    // meet its own, in the cells its box covers.
    const Grid grid = grid_of(items, x, dx, m_cell, grow);
    std::vector<int> seen(items.size(), -1);
    for (size_t k = 0; k < probes.size(); ++k) {
      Vec3 lo, hi;
      swept_box(probes[k], x, dx, 0.0, lo, hi);
      for (long a = std::floor(lo.x() / m_cell); a <= std::floor(hi.x() / m_cell); ++a)
        for (long b = std::floor(lo.y() / m_cell); b <= std::floor(hi.y() / m_cell); ++b)
          for (long c = std::floor(lo.z() / m_cell); c <= std::floor(hi.z() / m_cell); ++c) {
            const auto it = grid.find({a, b, c});
            if (it == grid.end()) continue;
            for (int f : it->second) {
              if (seen[f] == static_cast<int>(k) || (edges && f <= static_cast<int>(k))) continue;
              seen[f] = static_cast<int>(k);
              const auto& item = items[f];
              // Neighbours (sharing a corner) are held apart by the elements between them.
              bool shared = false;
              for (int v : probes[k])
                shared = shared || std::find(item.begin(), item.end(), v) != item.end();
              Vec3 lo2, hi2;
              swept_box(item, x, dx, grow, lo2, hi2);
              if (!shared && boxes_meet(lo, hi, lo2, hi2))
                out.push_back(edges ? Pair{true, static_cast<int>(k), f}
                                    : Pair{false, probes[k][0], f});
            }
          }
    }
  };
  std::vector<std::array<int, 1>> points;
  for (int p : m_points) points.push_back({p});
  visit(m_faces, points, false);
  visit(m_edges, m_edges, true);
  return out;
}

void SelfContact::find_pairs(const Eigen::VectorXd& x) {
  m_pairs = candidates(x, Eigen::VectorXd(), m_search);
}

bool SelfContact::crosses(const Eigen::VectorXd& x) const {
  if (!x.allFinite()) return true;  // no surface to speak of: refused like a crossing one
  TriMesh mesh;
  // Points off the surface are in no face; zero, not Eigen's uninitialized values.
  mesh.vertices.assign(x.size() / 3, Vec3::Zero());
  for (int p : m_points) mesh.vertices[p] = point(x, p);
  mesh.faces = m_faces;
  return !find_self_intersections(mesh, 1).empty();
}

double SelfContact::energy(const Eigen::VectorXd& x) const {
  double e = 0;
  for (const Pair& pair : m_pairs) e += barrier(m_k, m_skin, distance(x, pair)).energy;
  return e;
}

int SelfContact::add(const Eigen::VectorXd& x, Eigen::VectorXd& g,
                     std::vector<Eigen::Triplet<double>>* h,
                     std::vector<Eigen::Triplet<double>>* transverse) const {
  int pressed = 0;
  for (const Pair& pair : m_pairs) {
    if (!(distance(x, pair) < m_skin)) continue;
    const std::array<int, 4> node = nodes(pair);
    Vec12 y;
    for (int j = 0; j < 4; ++j) y.segment<3>(3 * j) = point(x, node[j]);
    double d = 0;
    const Vec12 dd = distance_gradient(pair.edges, y, d);
    ++pressed;
    const Barrier b = barrier(m_k, m_skin, d);
    for (int j = 0; j < 4; ++j) g.segment<3>(3 * node[j]) += b.slope * dd.segment<3>(3 * j);
    if (!h) continue;
    const Mat12 full =
        b.curvature * dd * dd.transpose() + b.slope * distance_hessian(pair.edges, y, d);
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
  // A pair's distance moves no faster than the largest move of one side's point relative to
  // the other's, `move` over the whole step. Additive CCD (Li et al. 2021): from the step's
  // start, advance by what that bound allows, then measure the distance again, until the step
  // ends or the pair has used its room (kRoom of its distance at the start). A pair that slides
  // past itself (the move along it, not toward) keeps its distance and so takes the whole step
  // in a few advances, where one bound would cut it to kRoom d / move.
  constexpr int kAdvances = 64;
  double alpha = 1;
  Eigen::VectorXd y = x;  // x, but for the pair's points at their advance
  for (const Pair& pair : m_pairs) {
    const std::array<int, 4> v = nodes(pair);
    const int split = pair.edges ? 2 : 1;  // the first side's points
    double move = 0;
    for (int i = 0; i < split; ++i)
      for (int j = split; j < 4; ++j)
        move = std::max(move, (dx.segment<3>(3 * v[i]) - dx.segment<3>(3 * v[j])).norm());
    if (!(move > 0)) continue;
    const double d0 = distance(x, pair), floor = (1 - kRoom) * d0;
    double t = 0;
    for (int k = 0; k < kAdvances && t < alpha; ++k) {
      const double d = k == 0 ? d0 : distance(y, pair);
      if (d <= floor) break;
      t = std::min(alpha, t + (d - floor) / move);
      for (int c : v)
        for (int a = 0; a < 3; ++a) y(3 * c + a) = x(3 * c + a) + t * dx(3 * c + a);
    }
    for (int c : v) y.segment<3>(3 * c) = x.segment<3>(3 * c);
    alpha = std::min(alpha, t);
  }
  return alpha;
}

}  // namespace medspring
