#include "medspring/fem/fem_model.hpp"

#include <algorithm>
#include <bitset>
#include <cmath>
#include <limits>

#include "medspring/core/error.hpp"

namespace medspring {

namespace {

constexpr int kColours = 256;  // the most tet colours kept apart

// Barycentric coordinates (L0 .. L3) of a point of the reference tet, xi = (L1, L2, L3).
using Barycentric = std::array<double, 4>;

// The 4-point rule of degree 2 (weights 1/4): each point nearer one corner.
constexpr double kNear = 0.5854101966249685, kFar = 0.1381966011250105;
constexpr Barycentric kQuadratic[4] = {{kNear, kFar, kFar, kFar},
                                       {kFar, kNear, kFar, kFar},
                                       {kFar, kFar, kNear, kFar},
                                       {kFar, kFar, kFar, kNear}};
constexpr Barycentric kCentroid = {0.25, 0.25, 0.25, 0.25};

// dL_k / dxi: L0 = 1 - xi1 - xi2 - xi3, Lk = xik.
Vec3 barycentric_gradient(int k) {
  return k == 0 ? Vec3(-1, -1, -1) : Vec3(Vec3::Unit(k - 1));
}

// dN_a / dxi at L for the 4 linear or 10 quadratic shape functions: corners L_i (2 L_i - 1),
// edges 4 L_i L_j (quadratic_mesh.hpp's order).
void reference_gradients(int per_tet, const Barycentric& L, Vec3* out) {
  if (per_tet == 4) {
    for (int k = 0; k < 4; ++k) out[k] = barycentric_gradient(k);
    return;
  }
  for (int k = 0; k < 4; ++k) out[k] = (4 * L[k] - 1) * barycentric_gradient(k);
  for (int e = 0; e < 6; ++e) {
    const int i = kTet10Edges[e][0], j = kTet10Edges[e][1];
    out[4 + e] = 4 * (L[j] * barycentric_gradient(i) + L[i] * barycentric_gradient(j));
  }
}

int quadrature_points(int per_tet) {
  return per_tet == 4 ? 1 : 4;
}
const Barycentric& quadrature_point(int per_tet, int q) {
  return per_tet == 4 ? kCentroid : kQuadratic[q];
}

// The reference gradients at every quadrature point, computed once per order.
const std::vector<Vec3>& reference_table(int per_tet) {
  static const std::array<std::vector<Vec3>, 2> kTables = [] {
    std::array<std::vector<Vec3>, 2> t;
    for (int order = 0; order < 2; ++order) {
      const int n = order == 0 ? 4 : 10;
      t[order].resize(n * quadrature_points(n));
      for (int q = 0; q < quadrature_points(n); ++q)
        reference_gradients(n, quadrature_point(n, q), t[order].data() + n * q);
    }
    return t;
  }();
  return kTables[per_tet == 4 ? 0 : 1];
}

}  // namespace

FemModel::FemModel(const TetMesh& mesh, Material material, const Lame& lame,
                   const std::string& name)
    : m_mesh(mesh), m_nodes(mesh.nodes), m_per_tet(4), m_material(material), m_lame(lame) {
  const std::string problem = validate_tet_mesh(mesh);
  if (!problem.empty()) throw InputError(name, "is not a usable tetrahedral mesh: " + problem);
  m_tet_nodes.reserve(4 * mesh.tets.size());
  for (const Tet& t : mesh.tets) m_tet_nodes.insert(m_tet_nodes.end(), t.begin(), t.end());
  build(name);
}

FemModel::FemModel(const QuadraticTetMesh& mesh, Material material, const Lame& lame,
                   const std::string& name)
    : m_mesh(mesh.linear), m_nodes(mesh.nodes), m_per_tet(10), m_material(material), m_lame(lame) {
  const std::string problem = validate_tet_mesh(mesh.linear);
  if (!problem.empty()) throw InputError(name, "is not a usable tetrahedral mesh: " + problem);
  if (mesh.tets.size() != mesh.linear.tets.size())
    throw InputError(name, "has a quadratic tet count that is not its corners' mesh's");
  m_tet_nodes.reserve(10 * mesh.tets.size());
  for (const Tet10& t : mesh.tets) m_tet_nodes.insert(m_tet_nodes.end(), t.begin(), t.end());
  build(name);
}

void FemModel::build(const std::string& name) {
  const int tets = m_mesh.num_tets(), n = num_points(), per = m_per_tet;
  for (int v : m_tet_nodes)
    if (v < 0 || v >= n) throw InputError(name, "has a tet node outside its nodes");
  m_dm_inv.resize(tets);
  m_volume.resize(tets);
  for (int t = 0; t < tets; ++t) {
    const int* e = tet_nodes(t);
    Mat3 dm;
    for (int a = 0; a < 3; ++a) dm.col(a) = m_nodes[e[a + 1]] - m_nodes[e[0]];
    m_volume[t] = dm.determinant() / 6;
    m_dm_inv[t] = dm.inverse();
  }
  // The pattern: for each node, its neighbours through tets (itself included), sorted; the
  // column of each of its coordinates holds the three rows of each neighbour.
  std::vector<std::vector<int>> neighbours(n);
  for (int t = 0; t < tets; ++t)
    for (int a = 0; a < per; ++a)
      for (int b = 0; b < per; ++b) neighbours[tet_nodes(t)[a]].push_back(tet_nodes(t)[b]);
  std::vector<int> outer(3 * n + 1, 0);
  for (int i = 0; i < n; ++i) {
    std::vector<int>& v = neighbours[i];
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
    for (int l = 0; l < 3; ++l)
      outer[3 * i + l + 1] = outer[3 * i + l] + 3 * static_cast<int>(v.size());
  }
  m_pattern.resize(3 * n, 3 * n);
  m_pattern.resizeNonZeros(outer.back());
  std::copy(outer.begin(), outer.end(), m_pattern.outerIndexPtr());
  for (int i = 0; i < n; ++i)
    for (int l = 0; l < 3; ++l) {
      int* rows = m_pattern.innerIndexPtr() + outer[3 * i + l];
      for (int j : neighbours[i])
        for (int k = 0; k < 3; ++k) *rows++ = 3 * j + k;
    }
  std::fill_n(m_pattern.valuePtr(), m_pattern.nonZeros(), 0.0);
  m_slot.resize(static_cast<size_t>(tets) * per * per);
  for (int t = 0; t < tets; ++t) {
    const int* e = tet_nodes(t);
    for (int a = 0; a < per; ++a)
      for (int b = 0; b < per; ++b) {
        const std::vector<int>& v = neighbours[e[b]];
        const int pos = static_cast<int>(std::lower_bound(v.begin(), v.end(), e[a]) - v.begin());
        m_slot[(static_cast<size_t>(t) * per + a) * per + b] = outer[3 * e[b]] + 3 * pos;
      }
  }
  // Greedy colouring: each tet takes the first colour none of its nodes has yet. Past 255
  // colours (a node in hundreds of tets) the rest share one last colour, done by one thread.
  std::vector<std::bitset<kColours>> used(n);
  std::vector<int> colour(tets);
  int colours = 0;
  for (int t = 0; t < tets; ++t) {
    std::bitset<kColours> taken;
    for (int a = 0; a < per; ++a) taken |= used[tet_nodes(t)[a]];
    int c = 0;
    while (c < kColours - 1 && taken[c]) ++c;
    colour[t] = c;
    if (c < kColours - 1)
      for (int a = 0; a < per; ++a) used[tet_nodes(t)[a]].set(c);
    colours = std::max(colours, c + 1);
  }
  m_colour_start.assign(colours + 1, 0);
  for (int c : colour) ++m_colour_start[c + 1];
  for (int c = 0; c < colours; ++c) m_colour_start[c + 1] += m_colour_start[c];
  m_by_colour.resize(tets);
  std::vector<int> next(m_colour_start.begin(), m_colour_start.end() - 1);
  for (int t = 0; t < tets; ++t) m_by_colour[next[colour[t]]++] = t;
}

template <class Body>
void FemModel::for_each_tet_by_colour(const Body& body) const {
  const int colours = static_cast<int>(m_colour_start.size()) - 1;
  for (int c = 0; c < colours; ++c) {
    const int begin = m_colour_start[c], end = m_colour_start[c + 1];
    // The shared last colour (if any tet got there) may have tets that touch: one thread.
    const int threads = c == kColours - 1 ? 1 : m_threads;
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1)
    for (int k = begin; k < end; ++k) body(m_by_colour[k]);
  }
}

Eigen::VectorXd FemModel::rest_positions() const {
  Eigen::VectorXd x(3 * num_points());
  for (int i = 0; i < num_points(); ++i) x.segment<3>(3 * i) = m_nodes[i];
  return x;
}

void FemModel::shape_gradients(int t, int q, Vec3* grad) const {
  const Vec3* ref = reference_table(m_per_tet).data() + m_per_tet * q;
  const Mat3 map = m_dm_inv[t].transpose();
  for (int a = 0; a < m_per_tet; ++a) grad[a] = map * ref[a];
}

Mat3 FemModel::deformation(const Eigen::VectorXd& x, int t, int q) const {
  std::array<Vec3, 10> grad;
  shape_gradients(t, q, grad.data());
  const int* e = tet_nodes(t);
  Mat3 F = Mat3::Zero();
  for (int a = 0; a < m_per_tet; ++a) F += x.segment<3>(3 * e[a]) * grad[a].transpose();
  return F;
}

double FemModel::energy(const Eigen::VectorXd& x) const {
  const int points = quadrature_points(m_per_tet);
  std::vector<double> e(m_mesh.tets.size());
#pragma omp parallel for schedule(static) num_threads(m_threads) if (m_threads > 1)
  for (int t = 0; t < m_mesh.num_tets(); ++t) {
    double sum = 0;
    for (int q = 0; q < points; ++q)
      sum += strain_energy_density(m_material, deformation(x, t, q), m_lame);
    e[t] = m_volume[t] / points * sum;
  }
  double sum = 0;
  for (double v : e) sum += v;  // in tet order: the same sum at every thread count
  return std::isfinite(sum) ? sum : std::numeric_limits<double>::infinity();
}

void FemModel::gradient(const Eigen::VectorXd& x, Eigen::VectorXd& g) const {
  g.setZero(x.size());
  const int points = quadrature_points(m_per_tet);
  for_each_tet_by_colour([&](int t) {
    std::array<Vec3, 10> grad;
    const int* e = tet_nodes(t);
    for (int q = 0; q < points; ++q) {
      shape_gradients(t, q, grad.data());
      Mat3 F = Mat3::Zero();
      for (int a = 0; a < m_per_tet; ++a) F += x.segment<3>(3 * e[a]) * grad[a].transpose();
      const Mat3 P = m_volume[t] / points * first_piola(m_material, F, m_lame);
      for (int a = 0; a < m_per_tet; ++a) g.segment<3>(3 * e[a]) += P * grad[a];
    }
  });
}

void FemModel::add_tet_hessian(const Eigen::VectorXd& x, int t, bool project, double* values,
                               const int* outer) const {
  const int points = quadrature_points(m_per_tet);
  const int* e = tet_nodes(t);
  std::array<Vec3, 10> grad;
  std::array<Eigen::Matrix<double, 9, 3>, 10> partial;  // per node m: A's columns against b_m
  for (int q = 0; q < points; ++q) {
    shape_gradients(t, q, grad.data());
    Mat3 F = Mat3::Zero();
    for (int a = 0; a < m_per_tet; ++a) F += x.segment<3>(3 * e[a]) * grad[a].transpose();
    Mat9 a = piola_tangent(m_material, F, m_lame);
    if (project) a = project_psd(a);
    a *= m_volume[t] / points;
    // block(n, m)(r, l) = sum_{j,p} a(r + 3j, l + 3p) b_n(j) b_m(p), in two passes.
    for (int m = 0; m < m_per_tet; ++m)
      for (int l = 0; l < 3; ++l)
        partial[m].col(l) =
            grad[m](0) * a.col(l) + grad[m](1) * a.col(l + 3) + grad[m](2) * a.col(l + 6);
    for (int n = 0; n < m_per_tet; ++n)
      for (int m = 0; m < m_per_tet; ++m) {
        const Mat3 block = grad[n](0) * partial[m].block<3, 3>(0, 0) +
                           grad[n](1) * partial[m].block<3, 3>(3, 0) +
                           grad[n](2) * partial[m].block<3, 3>(6, 0);
        const int stride = outer[3 * e[m] + 1] - outer[3 * e[m]];  // entries per column of e[m]
        double* v = values + m_slot[(static_cast<size_t>(t) * m_per_tet + n) * m_per_tet + m];
        for (int l = 0; l < 3; ++l)
          for (int r = 0; r < 3; ++r) v[l * stride + r] += block(r, l);
      }
  }
}

Eigen::SparseMatrix<double> FemModel::hessian(const Eigen::VectorXd& x, bool project) const {
  Eigen::SparseMatrix<double> h = m_pattern;
  double* values = h.valuePtr();
  const int* outer = h.outerIndexPtr();
  for_each_tet_by_colour([&](int t) { add_tet_hessian(x, t, project, values, outer); });
  return h;
}

double FemModel::volume(const Eigen::VectorXd& x) const {
  // det F is constant on a linear tet and cubic on a quadratic one: the centroid, or the
  // 5-point rule of degree 3 (Keast 1986: -4/5 at the centroid, 9/20 at each point (1/2, 1/6,
  // 1/6, 1/6)), integrates it exactly.
  std::vector<std::pair<Barycentric, double>> rule = {{kCentroid, 1.0}};
  if (m_per_tet == 10) {
    rule = {{kCentroid, -0.8}};
    for (int k = 0; k < 4; ++k) {
      Barycentric L = {1.0 / 6, 1.0 / 6, 1.0 / 6, 1.0 / 6};
      L[k] = 0.5;
      rule.push_back({L, 0.45});
    }
  }
  double v = 0;
  std::array<Vec3, 10> ref;
  for (const auto& [L, w] : rule) {
    reference_gradients(m_per_tet, L, ref.data());
    for (int t = 0; t < m_mesh.num_tets(); ++t) {
      const int* e = tet_nodes(t);
      Mat3 F = Mat3::Zero();
      for (int a = 0; a < m_per_tet; ++a)
        F += x.segment<3>(3 * e[a]) * (m_dm_inv[t].transpose() * ref[a]).transpose();
      v += w * m_volume[t] * F.determinant();
    }
  }
  return v;
}

double FemModel::min_jacobian(const Eigen::VectorXd& x) const {
  double j = std::numeric_limits<double>::infinity();
  for (int t = 0; t < m_mesh.num_tets(); ++t)
    for (int q = 0; q < quadrature_points(m_per_tet); ++q)
      j = std::min(j, deformation(x, t, q).determinant());
  return j;
}

}  // namespace medspring
