#include "fem/fem_model.hpp"

#include <cmath>
#include <limits>

#include "core/error.hpp"

namespace medspring {

namespace {

// b_n: dF/dx_n = e_k b_n^T; b_1..b_3 are the rows of Dm^-1, b_0 minus their sum.
std::array<Vec3, 4> shape_gradients(const Mat3& dm_inv) {
  std::array<Vec3, 4> b;
  for (int a = 0; a < 3; ++a) b[a + 1] = dm_inv.row(a).transpose();
  b[0] = -(b[1] + b[2] + b[3]);
  return b;
}

}  // namespace

FemModel::FemModel(const TetMesh& mesh, Material material, const Lame& lame, const std::string& name)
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
  double e = 0;
  for (int t = 0; t < m_mesh.num_tets(); ++t) {
    e += m_volume[t] * strain_energy_density(m_material, deformation(x, t), m_lame);
    if (!std::isfinite(e)) return std::numeric_limits<double>::infinity();
  }
  return e;
}

void FemModel::gradient(const Eigen::VectorXd& x, Eigen::VectorXd& g) const {
  g.setZero(x.size());
  for (int t = 0; t < m_mesh.num_tets(); ++t) {
    const Mat3 P = first_piola(m_material, deformation(x, t), m_lame);
    const std::array<Vec3, 4> b = shape_gradients(m_dm_inv[t]);
    for (int n = 0; n < 4; ++n) g.segment<3>(3 * m_mesh.tets[t][n]) += m_volume[t] * (P * b[n]);
  }
}

Eigen::SparseMatrix<double> FemModel::hessian(const Eigen::VectorXd& x, bool project) const {
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(144 * m_mesh.tets.size());
  for (int t = 0; t < m_mesh.num_tets(); ++t) {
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
        for (int k = 0; k < 3; ++k)
          for (int l = 0; l < 3; ++l) triplets.emplace_back(3 * e[n] + k, 3 * e[m] + l, block(k, l));
      }
  }
  Eigen::SparseMatrix<double> h(3 * m_mesh.num_nodes(), 3 * m_mesh.num_nodes());
  h.setFromTriplets(triplets.begin(), triplets.end());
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
