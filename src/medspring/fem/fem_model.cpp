#include "medspring/fem/fem_model.hpp"

#include <algorithm>
#include <bitset>
#include <cmath>
#include <limits>

#include "medspring/core/error.hpp"

namespace medspring {

namespace {

constexpr int kColours = 256;  // the most tet colours kept apart

// b_n: dF/dx_n = e_k b_n^T; b_1..b_3 are the rows of Dm^-1, b_0 minus their sum.
std::array<Vec3, 4> shape_gradients(const Mat3& dm_inv) {
  std::array<Vec3, 4> b;
  for (int a = 0; a < 3; ++a) b[a + 1] = dm_inv.row(a).transpose();
  b[0] = -(b[1] + b[2] + b[3]);
  return b;
}

}  // namespace

FemModel::FemModel(const TetMesh& mesh, Material material, const Lame& lame,
                   const std::string& name)
    : m_mesh(mesh), m_material(material), m_lame(lame) {
  const std::string problem = validate_tet_mesh(mesh);
  if (!problem.empty()) throw InputError(name, "is not a usable tetrahedral mesh: " + problem);
  m_dm_inv.resize(mesh.tets.size());
  m_volume.resize(mesh.tets.size());
  for (size_t t = 0; t < mesh.tets.size(); ++t) {
    const Tet& e = mesh.tets[t];
    Mat3 dm;
    for (int a = 0; a < 3; ++a) dm.col(a) = mesh.nodes[e[a + 1]] - mesh.nodes[e[0]];
    m_volume[t] = dm.determinant() / 6;
    m_dm_inv[t] = dm.inverse();
  }
  // The pattern: for each node, its neighbours through tets (itself included), sorted; the
  // column of each of its coordinates holds the three rows of each neighbour.
  const int n = mesh.num_nodes();
  std::vector<std::vector<int>> neighbours(n);
  for (const Tet& e : mesh.tets)
    for (int a : e)
      for (int b : e) neighbours[a].push_back(b);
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
  m_slot.resize(mesh.tets.size());
  for (size_t t = 0; t < mesh.tets.size(); ++t) {
    const Tet& e = mesh.tets[t];
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b) {
        const std::vector<int>& v = neighbours[e[b]];
        const int pos = static_cast<int>(std::lower_bound(v.begin(), v.end(), e[a]) - v.begin());
        m_slot[t][4 * a + b] = outer[3 * e[b]] + 3 * pos;
      }
  }
  // Greedy colouring: each tet takes the first colour none of its nodes has yet. Past 255
  // colours (a node in hundreds of tets) the rest share one last colour, done by one thread.
  std::vector<std::bitset<kColours>> used(n);
  std::vector<int> colour(mesh.tets.size());
  int colours = 0;
  for (size_t t = 0; t < mesh.tets.size(); ++t) {
    const Tet& e = mesh.tets[t];
    const std::bitset<kColours> taken = used[e[0]] | used[e[1]] | used[e[2]] | used[e[3]];
    int c = 0;
    while (c < kColours - 1 && taken[c]) ++c;
    colour[t] = c;
    if (c < kColours - 1)
      for (int a : e) used[a].set(c);
    colours = std::max(colours, c + 1);
  }
  m_colour_start.assign(colours + 1, 0);
  for (int c : colour) ++m_colour_start[c + 1];
  for (int c = 0; c < colours; ++c) m_colour_start[c + 1] += m_colour_start[c];
  m_by_colour.resize(mesh.tets.size());
  std::vector<int> next(m_colour_start.begin(), m_colour_start.end() - 1);
  for (size_t t = 0; t < mesh.tets.size(); ++t)
    m_by_colour[next[colour[t]]++] = static_cast<int>(t);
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
  Eigen::VectorXd x(3 * m_mesh.num_nodes());
  for (int i = 0; i < m_mesh.num_nodes(); ++i) x.segment<3>(3 * i) = m_mesh.nodes[i];
  return x;
}

Mat3 FemModel::deformation(const Eigen::VectorXd& x, int t) const {
  const Tet& e = m_mesh.tets[t];
  Mat3 ds;
  for (int a = 0; a < 3; ++a) ds.col(a) = x.segment<3>(3 * e[a + 1]) - x.segment<3>(3 * e[0]);
  return ds * m_dm_inv[t];
}

double FemModel::energy(const Eigen::VectorXd& x) const {
  std::vector<double> e(m_mesh.tets.size());
#pragma omp parallel for schedule(static) num_threads(m_threads) if (m_threads > 1)
  for (int t = 0; t < m_mesh.num_tets(); ++t)
    e[t] = m_volume[t] * strain_energy_density(m_material, deformation(x, t), m_lame);
  double sum = 0;
  for (double v : e) sum += v;  // in tet order: the same sum at every thread count
  return std::isfinite(sum) ? sum : std::numeric_limits<double>::infinity();
}

void FemModel::gradient(const Eigen::VectorXd& x, Eigen::VectorXd& g) const {
  g.setZero(x.size());
  for_each_tet_by_colour([&](int t) {
    const Mat3 P = m_volume[t] * first_piola(m_material, deformation(x, t), m_lame);
    const std::array<Vec3, 4> b = shape_gradients(m_dm_inv[t]);
    for (int n = 0; n < 4; ++n) g.segment<3>(3 * m_mesh.tets[t][n]) += P * b[n];
  });
}

Eigen::SparseMatrix<double> FemModel::hessian(const Eigen::VectorXd& x, bool project) const {
  Eigen::SparseMatrix<double> h = m_pattern;
  double* values = h.valuePtr();
  const int* outer = h.outerIndexPtr();
  for_each_tet_by_colour([&](int t) {
    Mat9 a = piola_tangent(m_material, deformation(x, t), m_lame);
    if (project) a = project_psd(a);
    const std::array<Vec3, 4> b = shape_gradients(m_dm_inv[t]);
    const Tet& e = m_mesh.tets[t];
    for (int n = 0; n < 4; ++n)
      for (int m = 0; m < 4; ++m) {
        // block(k, l) = V sum_{j,q} a(k + 3j, l + 3q) b_n(j) b_m(q)
        Mat3 block = Mat3::Zero();
        for (int j = 0; j < 3; ++j)
          for (int q = 0; q < 3; ++q) block += (b[n](j) * b[m](q)) * a.block<3, 3>(3 * j, 3 * q);
        block *= m_volume[t];
        const int stride =
            outer[3 * e[m] + 1] - outer[3 * e[m]];  // entries per column of node e[m]
        double* v = values + m_slot[t][4 * n + m];
        for (int l = 0; l < 3; ++l)
          for (int r = 0; r < 3; ++r) v[l * stride + r] += block(r, l);
      }
  });
  return h;
}

double FemModel::volume(const Eigen::VectorXd& x) const {
  double v = 0;
  for (int t = 0; t < m_mesh.num_tets(); ++t) {
    const Tet& e = m_mesh.tets[t];
    Mat3 ds;
    for (int a = 0; a < 3; ++a) ds.col(a) = x.segment<3>(3 * e[a + 1]) - x.segment<3>(3 * e[0]);
    v += ds.determinant() / 6;
  }
  return v;
}

double FemModel::min_jacobian(const Eigen::VectorXd& x) const {
  double j = std::numeric_limits<double>::infinity();
  for (int t = 0; t < m_mesh.num_tets(); ++t) j = std::min(j, deformation(x, t).determinant());
  return j;
}

}  // namespace medspring
