#include "medspring/solve/low_rank_correction.hpp"

#include <algorithm>
#include <map>
#include <utility>

namespace medspring {

namespace {

// t (4 per cluster) = U^T y = sum over the pairs of [R c]x^T y_row = -sum [R c]x y_row, skew4 12
// doubles a pair (the columns of [R c]x), the pairs row by row, y 4 per row; and u . y where u
// is given (4 per row). Each cluster sums into four running sums by the pair's index (`sums`, 16
// per cluster): consecutive pairs are often one cluster's, and one sum in memory would wait on
// each addition in turn.
MEDSPRING_SIMD_CLONES double skew_transpose_times(int rows, const int* row_start,
                                                  const int* pair_cluster, const double* skew4,
                                                  const double* y, const double* u4, int clusters,
                                                  double* sums, double* t4) {
  std::fill(sums, sums + 16 * static_cast<size_t>(clusters), 0.0);
  Lane4 uy = {0, 0, 0, 0};
  for (int p = 0; p < rows; ++p) {
    const double* yr = y + 4 * static_cast<size_t>(p);
    if (u4) uy += load4(u4 + 4 * static_cast<size_t>(p)) * load4(yr);
    for (int k = row_start[p]; k < row_start[p + 1]; ++k) {
      const double* col = skew4 + 12 * static_cast<size_t>(k);
      double* sum = sums + 16 * static_cast<size_t>(pair_cluster[k]) + 4 * (k & 3);
      store4(sum,
             load4(sum) - (yr[0] * load4(col) + yr[1] * load4(col + 4) + yr[2] * load4(col + 8)));
    }
  }
  for (int f = 0; f < clusters; ++f) {
    const double* sum = sums + 16 * static_cast<size_t>(f);
    store4(t4 + 4 * static_cast<size_t>(f),
           (load4(sum) + load4(sum + 4)) + (load4(sum + 8) + load4(sum + 12)));
  }
  return uy[0] + uy[1] + uy[2];
}

// skew4 (12 doubles a pair) = the columns of [R_f c]x, R_f by columns in rot4 (12 a cluster), c
// 3 a pair. [v]x's columns are v x e_j = (0, v2, -v1), (-v2, 0, v0), (v1, -v0, 0): shuffles
// of v and -v, whose fourth lanes are zero.
MEDSPRING_SIMD_CLONES void skew_columns(int pairs, const int* pair_cluster, const double* c,
                                        const double* rot4, double* skew4) {
  for (int k = 0; k < pairs; ++k) {
    const double* r = rot4 + 12 * static_cast<size_t>(pair_cluster[k]);
    const double* ck = c + 3 * static_cast<size_t>(k);
    const Lane4 v = ck[0] * load4(r) + ck[1] * load4(r + 4) + ck[2] * load4(r + 8), nv = -v;
    double* col = skew4 + 12 * static_cast<size_t>(k);
    store4(col, shuffle4<3, 2, 5, 3>(v, nv));
    store4(col + 4, shuffle4<6, 3, 0, 3>(v, nv));
    store4(col + 8, shuffle4<1, 4, 3, 3>(v, nv));
  }
}

// Per cluster J = sum k (|d0|^2 I - d0 d0^T) over its springs, and per (cluster, P's row) pair
// c = sum k w d0, in a fixed order.
using PairMap = std::map<std::pair<int, int>, Eigen::Vector3d>;
void gather_pairs(const std::vector<const Spring*>& clustered, const std::vector<int>& row,
                  std::vector<Eigen::Matrix3d>& J, PairMap& pairs) {
  for (const Spring* s : clustered) {
    const Eigen::Vector3d& d0 = s->rest_vector;
    J[s->cluster] +=
        s->stiffness * (d0.squaredNorm() * Eigen::Matrix3d::Identity() - d0 * d0.transpose());
    for (int a = 0; a < s->count; ++a) {
      const int r = row[s->points[a]];
      if (r < 0) continue;
      auto [it, fresh] = pairs.try_emplace({s->cluster, r}, Eigen::Vector3d::Zero());
      it->second += s->stiffness * s->weights[a] * d0;
    }
  }
}

// A cluster whose rest vectors are all parallel cannot feel a turn about them; the
// regularisation leaves that axis alone (U has no part along it). A cluster without springs
// here has no columns in U: an identity block keeps M invertible, and J^-1 is zero.
void regularise_moments(std::vector<Eigen::Matrix3d>& J, std::vector<Eigen::Matrix3d>& inv_j) {
  const int clusters = static_cast<int>(J.size());
  inv_j.assign(clusters, Eigen::Matrix3d::Zero());
  for (int f = 0; f < clusters; ++f) {
    const double scale = J[f].trace();
    J[f] = scale > 0 ? Eigen::Matrix3d(J[f] + 1e-12 * scale * Eigen::Matrix3d::Identity())
                     : Eigen::Matrix3d::Identity();
    if (scale > 0) inv_j[f] = J[f].inverse();
  }
}

// V, one column per cluster and axis (and the volume term's u where given), each laid out
// rows x 3 (P acts on x, y, z alike): column 3 (3 f + axis) + coordinate.
Eigen::MatrixXd low_rank_columns(int rows, int dim, const std::vector<Eigen::Vector3d>& pair_c,
                                 const std::vector<int>& pair_cluster,
                                 const std::vector<int>& pair_row, bool volume,
                                 const std::vector<double>& volume_u) {
  const int m = volume ? dim - 1 : dim;
  Eigen::MatrixXd V = Eigen::MatrixXd::Zero(rows, 3 * dim);
  for (size_t k = 0; k < pair_c.size(); ++k)
    for (int axis = 0; axis < 3; ++axis) {
      const Eigen::Vector3d u = pair_c[k].cross(Eigen::Vector3d::Unit(axis));
      for (int c = 0; c < 3; ++c) V(pair_row[k], 3 * (3 * pair_cluster[k] + axis) + c) = u[c];
    }
  if (volume)
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < 3; ++c) V(r, 3 * m + c) = volume_u[3 * r + c];
  return V;
}

// C = J - U^T P^-1 U (W = P^-1 V) and its inverse into inv_c; U's column (f, axis) is
// c x e_axis on cluster f's rows only: sum over its pairs. False where C is not positive
// definite.
bool invert_capacitance(const std::vector<Eigen::Matrix3d>& J, const Eigen::MatrixXd& W,
                        const std::vector<Eigen::Vector3d>& pair_c,
                        const std::vector<int>& pair_cluster, const std::vector<int>& pair_row,
                        Eigen::MatrixXd& inv_c) {
  const int clusters = static_cast<int>(J.size()), m = 3 * clusters;
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(m, m);
  for (int f = 0; f < clusters; ++f) C.block<3, 3>(3 * f, 3 * f) = J[f];
  for (size_t k = 0; k < pair_c.size(); ++k)
    for (int axis = 0; axis < 3; ++axis) {
      const Eigen::Vector3d u = pair_c[k].cross(Eigen::Vector3d::Unit(axis));
      const int i = 3 * pair_cluster[k] + axis;
      for (int j = 0; j < m; ++j) C(i, j) -= u.dot(W.row(pair_row[k]).segment<3>(3 * j));
    }
  if (m == 0) return true;
  C = 0.5 * (C + C.transpose());
  const Eigen::LDLT<Eigen::MatrixXd> capacitance(C);
  if (capacitance.info() != Eigen::Success || !capacitance.isPositive() ||
      (capacitance.vectorD().array() <= 0).any())
    return false;
  inv_c = capacitance.solve(Eigen::MatrixXd::Identity(m, m));
  inv_c = 0.5 * (inv_c + inv_c.transpose()).eval();
  return true;
}

}  // namespace

bool LowRankCorrection::build(int clusters, const std::vector<const Spring*>& clustered,
                              const std::vector<int>& row, int rows,
                              const Eigen::SparseMatrix<double>& P, const std::vector<int>& order,
                              const std::vector<double>& volume_u, double volume_coef) {
  *this = LowRankCorrection();
  m_rows = rows;
  m_order = order;  // solve() lays vectors out even where there is nothing to correct
  const bool volume = volume_coef > 0 && volume_u.size() == 3 * static_cast<size_t>(rows);
  if (clustered.empty()) clusters = 0;
  if (clusters == 0 && !volume) return false;
  std::vector<Eigen::Matrix3d> J(clusters, Eigen::Matrix3d::Zero());
  PairMap pairs;  // (cluster, P's row) -> c
  gather_pairs(clustered, row, J, pairs);
  std::vector<int> pair_row;  // P's rows
  for (const auto& [key, c] : pairs) {
    m_pair_cluster.push_back(key.first);
    pair_row.push_back(key.second);
    m_pair_c.push_back(c);
  }
  regularise_moments(J, m_inv_j);
  // P^-1 V, one column per cluster and axis (and the volume term's u).
  const int m = 3 * clusters, dim = m + (volume ? 1 : 0);  // M's
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> p_factor(P);
  if (p_factor.info() != Eigen::Success) return false;
  const Eigen::MatrixXd W = p_factor.solve(
      low_rank_columns(rows, dim, m_pair_c, m_pair_cluster, pair_row, volume, volume_u));
  if (!invert_capacitance(J, W, m_pair_c, m_pair_cluster, pair_row, m_inv_c)) return false;
  m_clusters = clusters;
  if (volume) lay_out_volume(volume_u, volume_coef, W, m);
  order_pairs_by_row(pair_row);
  m_pair_skew4.assign(12 * m_pair_c.size(), 0.0);
  m_rotation4.assign(12 * static_cast<size_t>(clusters), 0.0);
  m_t4.assign(4 * static_cast<size_t>(clusters), 0.0);
  m_sums.assign(16 * static_cast<size_t>(clusters), 0.0);
  m_s4.assign(4 * static_cast<size_t>(clusters), 0.0);
  m_t.setZero(dim);
  m_s.setZero(dim);
  set_rotations(std::vector<Eigen::Matrix3d>(clusters, Eigen::Matrix3d::Identity()));
  return true;
}

// u and w = P^-1 u (W's columns from 3 m) laid out, and d = -1/coef - u . w (M's last entry:
// negative).
void LowRankCorrection::lay_out_volume(const std::vector<double>& volume_u, double volume_coef,
                                       const Eigen::MatrixXd& W, int m) {
  m_volume_coef = volume_coef;
  m_volume_u4 = Buffer4(4 * static_cast<size_t>(m_rows), 0.0);
  m_volume_w4 = Buffer4(4 * static_cast<size_t>(m_rows), 0.0);
  m_volume_d = -1.0 / volume_coef;
  for (int r = 0; r < m_rows; ++r)
    for (int c = 0; c < 3; ++c) {
      m_volume_u4[4 * static_cast<size_t>(m_order[r]) + c] = volume_u[3 * r + c];
      m_volume_w4[4 * static_cast<size_t>(m_order[r]) + c] = W(r, 3 * m + c);
      m_volume_d -= volume_u[3 * r + c] * W(r, 3 * m + c);
    }
}

// The pairs came out of the map cluster by cluster; they run row by row of the layout (every row
// has its range in m_row_start, even one without pairs), so each kernel reads them in turn.
void LowRankCorrection::order_pairs_by_row(const std::vector<int>& pair_row) {
  const std::vector<int>& order = m_order;
  std::vector<int> by_row(pair_row.size());
  for (size_t k = 0; k < by_row.size(); ++k) by_row[k] = static_cast<int>(k);
  std::stable_sort(by_row.begin(), by_row.end(),
                   [&](int a, int b) { return order[pair_row[a]] < order[pair_row[b]]; });
  std::vector<int> cluster_by_row(by_row.size());
  std::vector<Eigen::Vector3d> c_by_row(by_row.size());
  m_row_start.assign(m_rows + 1, 0);
  for (size_t k = 0; k < by_row.size(); ++k) {
    cluster_by_row[k] = m_pair_cluster[by_row[k]];
    c_by_row[k] = m_pair_c[by_row[k]];
    ++m_row_start[order[pair_row[by_row[k]]] + 1];
  }
  for (int r = 0; r < m_rows; ++r) m_row_start[r + 1] += m_row_start[r];
  m_pair_cluster = std::move(cluster_by_row);
  m_pair_c = std::move(c_by_row);
}

void LowRankCorrection::set_rotations(const std::vector<Eigen::Matrix3d>& R) {
  if (m_clusters == 0) return set_cross_terms();
  m_rotation = R;
  for (int f = 0; f < m_clusters; ++f)
    for (int j = 0; j < 3; ++j)
      for (int a = 0; a < 3; ++a) m_rotation4[12 * f + 4 * j + a] = R[f](a, j);
  static_assert(sizeof(Eigen::Vector3d) == 3 * sizeof(double),
                "m_pair_c is read as 3 doubles a pair");
  skew_columns(static_cast<int>(m_pair_c.size()), m_pair_cluster.data(), m_pair_c.data()->data(),
               m_rotation4.data(), m_pair_skew4.data());
  set_cross_terms();
}

void LowRankCorrection::set_cross_terms() {
  // M = [[C, b], [b^T, d]] with b = -(U R)^T w: exact within a cluster, as C's blocks are. M^-1 t
  // is then C^-1 t_f + q beta over the clusters and -beta for the volume term, with
  //   q = C^-1 b,   beta = (q . t_f - t_v) / (d - b . q)   (the Schur complement, negative).
  m_schur = m_volume_d;
  if (m_volume_u4.empty() || m_clusters == 0) return;
  Eigen::VectorXd b(3 * m_clusters + 1);
  transpose_times(m_volume_w4.data(), b);
  b = -b.head(3 * m_clusters).eval();
  m_q.noalias() = m_inv_c * b;
  m_schur = m_volume_d - b.dot(m_q);
}

void LowRankCorrection::transpose_times(const double* y4, Eigen::VectorXd& t) const {
  const double uy = skew_transpose_times(
      m_rows, m_row_start.data(), m_pair_cluster.data(), m_pair_skew4.data(), y4,
      m_volume_u4.empty() ? nullptr : m_volume_u4.data(), m_clusters, m_sums.data(), m_t4.data());
  for (int f = 0; f < m_clusters; ++f)
    t.segment<3>(3 * f) =
        m_rotation[f].transpose() * Eigen::Map<const Eigen::Vector3d>(m_t4.data() + 4 * f);
  if (!m_volume_u4.empty()) t[3 * m_clusters] = uy;
}

void LowRankCorrection::set_coefficients(const double* y4) const {
  transpose_times(y4, m_t);
  const int m = 3 * m_clusters;
  if (m > 0) m_s.head(m).noalias() = m_inv_c * m_t.head(m);
  if (!m_volume_u4.empty()) {
    const double beta = ((m > 0 ? m_q.dot(m_t.head(m)) : 0.0) - m_t[m]) / m_schur;
    if (m > 0) m_s.head(m) += beta * m_q;
    m_s[m] = -beta;
  }
  for (int f = 0; f < m_clusters; ++f)
    Eigen::Map<Eigen::Vector3d>(m_s4.data() + 4 * f) =
        m_rotation[f] * Eigen::Vector3d(m_s.segment<3>(3 * f));
  m_s_volume = m_volume_u4.empty() ? 0.0 : m_s[m];
}

void LowRankCorrection::add_product(const double* v3, double* out3) const {
  if (empty()) return;
  const std::vector<double> v4 = to_layout(v3);
  // -U R J^-1 R^T U^T v, and coef u (u . v): row_term() with those as s.
  Eigen::VectorXd t(size());
  transpose_times(v4.data(), t);
  for (int f = 0; f < m_clusters; ++f)
    Eigen::Map<Eigen::Vector3d>(m_s4.data() + 4 * f) =
        -(m_rotation[f] * (m_inv_j[f] * t.segment<3>(3 * f)));
  m_s_volume = m_volume_u4.empty() ? 0.0 : m_volume_coef * t[3 * m_clusters];
  const std::vector<double> w4 = row_terms();
  std::vector<double> w3(3 * static_cast<size_t>(m_rows));
  from_layout(w4, w3.data());
  for (size_t k = 0; k < w3.size(); ++k) out3[k] += w3[k];
}

std::vector<double> LowRankCorrection::row_terms() const {
  std::vector<double> v4(4 * static_cast<size_t>(m_rows), 0.0);
  const Rows view = rows();
  for (int p = 0; p < m_rows; ++p)
    store4(v4.data() + 4 * static_cast<size_t>(p), row_term(view, p));
  return v4;
}

std::vector<double> LowRankCorrection::to_layout(const double* v3) const {
  std::vector<double> v4(4 * static_cast<size_t>(m_rows), 0.0);
  for (int r = 0; r < m_rows; ++r)
    for (int c = 0; c < 3; ++c) v4[4 * static_cast<size_t>(m_order[r]) + c] = v3[3 * r + c];
  return v4;
}

void LowRankCorrection::from_layout(const std::vector<double>& v4, double* v3) const {
  for (int r = 0; r < m_rows; ++r)
    for (int c = 0; c < 3; ++c) v3[3 * r + c] = v4[4 * static_cast<size_t>(m_order[r]) + c];
}

}  // namespace medspring
