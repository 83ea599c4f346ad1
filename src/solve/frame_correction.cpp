#include "solve/frame_correction.hpp"

#include <map>
#include <utility>

namespace medspring {

namespace {

// skew4: 12 doubles a pair, the columns of [R c]x.
// t (4 per frame) = sum over each frame's pairs of [R c]x^T y_row = -sum [R c]x y_row.
MEDSPRING_SIMD_CLONES void skew_transpose_times(int frames, const int* frame_start, const int* pair_row,
                                                const double* skew4, const double* y, double* t4) {
  for (int f = 0; f < frames; ++f) {
    Lane4 sum = {0, 0, 0, 0};
    for (int k = frame_start[f]; k < frame_start[f + 1]; ++k) {
      const double* yr = y + 3 * static_cast<size_t>(pair_row[k]);
      const double* col = skew4 + 12 * static_cast<size_t>(k);
      sum -= yr[0] * load4(col) + yr[1] * load4(col + 4) + yr[2] * load4(col + 8);
    }
    store4(t4 + 4 * static_cast<size_t>(f), sum);
  }
}

// out (3 per row) = sum over each row's pairs of [R c]x s_frame, s 4 per frame.
MEDSPRING_SIMD_CLONES void skew_times(int rows, const int* row_start, const int* row_pair, const int* pair_frame,
                                      const double* skew4, const double* s4, double* out) {
  for (int r = 0; r < rows; ++r) {
    Lane4 sum = {0, 0, 0, 0};
    for (int e = row_start[r]; e < row_start[r + 1]; ++e) {
      const int k = row_pair[e];
      const double* sf = s4 + 4 * static_cast<size_t>(pair_frame[k]);
      const double* col = skew4 + 12 * static_cast<size_t>(k);
      sum += sf[0] * load4(col) + sf[1] * load4(col + 4) + sf[2] * load4(col + 8);
    }
    double* o = out + 3 * static_cast<size_t>(r);
    o[0] = sum[0];
    o[1] = sum[1];
    o[2] = sum[2];
  }
}

}  // namespace

bool FrameCorrection::build(int frames, const std::vector<const Spring*>& framed, const std::vector<int>& row, int rows,
                            const Eigen::SparseMatrix<double>& P) {
  m_frames = 0;
  m_pair_row.clear();
  m_pair_frame.clear();
  m_pair_c.clear();
  if (framed.empty() || frames == 0) return false;
  std::vector<Eigen::Matrix3d> J(frames, Eigen::Matrix3d::Zero());
  std::map<std::pair<int, int>, Eigen::Vector3d> pairs;  // (frame, row) -> c, in a fixed order
  for (const Spring* s : framed) {
    const Eigen::Vector3d& d0 = s->rest_vector;
    J[s->frame] += s->stiffness * (d0.squaredNorm() * Eigen::Matrix3d::Identity() - d0 * d0.transpose());
    for (int a = 0; a < s->count; ++a) {
      const int r = row[s->points[a]];
      if (r < 0) continue;
      auto [it, fresh] = pairs.try_emplace({s->frame, r}, Eigen::Vector3d::Zero());
      it->second += s->stiffness * s->weights[a] * d0;
    }
  }
  for (const auto& [key, c] : pairs) {
    m_pair_frame.push_back(key.first);
    m_pair_row.push_back(key.second);
    m_pair_c.push_back(c);
  }
  // A frame whose rest vectors are all parallel cannot feel a turn about them; the
  // regularisation leaves that axis alone (U has no part along it). A frame without springs
  // here has no columns in U: an identity block keeps C invertible, and J^-1 is zero.
  m_inv_j.assign(frames, Eigen::Matrix3d::Zero());
  for (int f = 0; f < frames; ++f) {
    const double scale = J[f].trace();
    J[f] = scale > 0 ? Eigen::Matrix3d(J[f] + 1e-12 * scale * Eigen::Matrix3d::Identity()) : Eigen::Matrix3d::Identity();
    if (scale > 0) m_inv_j[f] = J[f].inverse();
  }
  // P^-1 U, one column per frame and axis, each laid out rows x 3 (P acts on x, y, z alike).
  const int m = 3 * frames;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> p_factor(P);
  if (p_factor.info() != Eigen::Success) return false;
  Eigen::MatrixXd U = Eigen::MatrixXd::Zero(rows, 3 * m);  // column 3 (3 f + axis) + coordinate
  for (size_t k = 0; k < m_pair_c.size(); ++k)
    for (int axis = 0; axis < 3; ++axis) {
      const Eigen::Vector3d u = m_pair_c[k].cross(Eigen::Vector3d::Unit(axis));
      for (int c = 0; c < 3; ++c) U(m_pair_row[k], 3 * (3 * m_pair_frame[k] + axis) + c) = u[c];
    }
  const Eigen::MatrixXd W = p_factor.solve(U);
  // C = J - U^T P^-1 U.
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(m, m);
  for (int f = 0; f < frames; ++f) C.block<3, 3>(3 * f, 3 * f) = J[f];
  // U's column (f, axis) is c x e_axis on frame f's rows only: sum over its pairs.
  for (size_t k = 0; k < m_pair_c.size(); ++k)
    for (int axis = 0; axis < 3; ++axis) {
      const Eigen::Vector3d u = m_pair_c[k].cross(Eigen::Vector3d::Unit(axis));
      const int i = 3 * m_pair_frame[k] + axis;
      for (int j = 0; j < m; ++j) C(i, j) -= u.dot(W.row(m_pair_row[k]).segment<3>(3 * j));
    }
  C = 0.5 * (C + C.transpose());
  const Eigen::LDLT<Eigen::MatrixXd> capacitance(C);
  if (capacitance.info() != Eigen::Success || !capacitance.isPositive() || (capacitance.vectorD().array() <= 0).any()) {
    m_pair_row.clear();
    m_pair_frame.clear();
    m_pair_c.clear();
    return false;
  }
  m_inv_capacitance = capacitance.solve(Eigen::MatrixXd::Identity(m, m));
  m_inv_capacitance = 0.5 * (m_inv_capacitance + m_inv_capacitance.transpose()).eval();
  m_frames = frames;
  // The pairs came out of the map frame by frame; index them by frame and by row.
  m_frame_start.assign(frames + 1, 0);
  for (int f : m_pair_frame) ++m_frame_start[f + 1];
  for (int f = 0; f < frames; ++f) m_frame_start[f + 1] += m_frame_start[f];
  m_row_start.assign(rows + 1, 0);
  for (int r : m_pair_row) ++m_row_start[r + 1];
  for (int r = 0; r < rows; ++r) m_row_start[r + 1] += m_row_start[r];
  m_row_pair.assign(m_pair_row.size(), 0);
  std::vector<int> fill(m_row_start.begin(), m_row_start.end() - 1);
  for (size_t k = 0; k < m_pair_row.size(); ++k) m_row_pair[fill[m_pair_row[k]]++] = static_cast<int>(k);
  m_work.assign(3 * static_cast<size_t>(rows), 0.0);
  m_pair_skew4.assign(12 * m_pair_c.size(), 0.0);
  m_t4.assign(4 * static_cast<size_t>(frames), 0.0);
  m_s4.assign(4 * static_cast<size_t>(frames), 0.0);
  set_rotations(std::vector<Eigen::Matrix3d>(frames, Eigen::Matrix3d::Identity()));
  return true;
}

void FrameCorrection::set_rotations(const std::vector<Eigen::Matrix3d>& R) {
  if (empty()) return;
  m_rotation = R;
  for (size_t k = 0; k < m_pair_c.size(); ++k) {
    const Eigen::Vector3d c = R[m_pair_frame[k]] * m_pair_c[k];
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector3d column = c.cross(Eigen::Vector3d::Unit(j));
      for (int a = 0; a < 3; ++a) m_pair_skew4[12 * k + 4 * j + a] = column[a];
    }
  }
}

void FrameCorrection::transpose_times(const double* y, Eigen::VectorXd& t) const {
  skew_transpose_times(m_frames, m_frame_start.data(), m_pair_row.data(), m_pair_skew4.data(), y, m_t4.data());
  t.resize(3 * m_frames);
  for (int f = 0; f < m_frames; ++f)
    t.segment<3>(3 * f) = m_rotation[f].transpose() * Eigen::Map<const Eigen::Vector3d>(m_t4.data() + 4 * f);
}

void FrameCorrection::set_times(const Eigen::VectorXd& s, double* out) const {
  for (int f = 0; f < m_frames; ++f)
    for (int a = 0; a < 3; ++a) m_s4[4 * f + a] = s[3 * f + a];
  skew_times(static_cast<int>(m_row_start.size()) - 1, m_row_start.data(), m_row_pair.data(), m_pair_frame.data(),
             m_pair_skew4.data(), m_s4.data(), out);
}

void FrameCorrection::turn_back(Eigen::VectorXd& s) const {
  for (int f = 0; f < m_frames; ++f) s.segment<3>(3 * f) = m_rotation[f] * Eigen::Vector3d(s.segment<3>(3 * f));
}

void FrameCorrection::subtract_rotations(const double* v, double* out) const {
  if (empty()) return;
  Eigen::VectorXd t;
  transpose_times(v, t);
  for (int f = 0; f < m_frames; ++f) t.segment<3>(3 * f) = m_inv_j[f] * t.segment<3>(3 * f);
  turn_back(t);
  std::vector<double> u(m_work.size(), 0.0);
  set_times(t, u.data());
  for (size_t k = 0; k < u.size(); ++k) out[k] -= u[k];
}

}  // namespace medspring
