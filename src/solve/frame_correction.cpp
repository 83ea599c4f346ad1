#include "solve/frame_correction.hpp"

#include <map>
#include <utility>

namespace medspring {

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
  m_capacitance.compute(C);
  if (m_capacitance.info() != Eigen::Success || !m_capacitance.isPositive() ||
      (m_capacitance.vectorD().array() <= 0).any()) {
    m_pair_row.clear();
    m_pair_frame.clear();
    m_pair_c.clear();
    return false;
  }
  m_frames = frames;
  m_work.assign(3 * static_cast<size_t>(rows), 0.0);
  m_pair_turned = m_pair_c;
  m_rotation.assign(frames, Eigen::Matrix3d::Identity());
  return true;
}

void FrameCorrection::set_rotations(const std::vector<Eigen::Matrix3d>& R) {
  if (empty()) return;
  m_rotation = R;
  for (size_t k = 0; k < m_pair_c.size(); ++k) m_pair_turned[k] = R[m_pair_frame[k]] * m_pair_c[k];
}

void FrameCorrection::transpose_times(const double* y, Eigen::VectorXd& t) const {
  t.setZero(3 * m_frames);
  // [c]x^T y = y x c.
  for (size_t k = 0; k < m_pair_turned.size(); ++k)
    t.segment<3>(3 * m_pair_frame[k]) += Eigen::Map<const Eigen::Vector3d>(y + 3 * m_pair_row[k]).cross(m_pair_turned[k]);
}

void FrameCorrection::add_times(const Eigen::VectorXd& s, double* out) const {
  for (size_t k = 0; k < m_pair_turned.size(); ++k)
    Eigen::Map<Eigen::Vector3d>(out + 3 * m_pair_row[k]) += m_pair_turned[k].cross(s.segment<3>(3 * m_pair_frame[k]));
}

void FrameCorrection::turn(Eigen::VectorXd& t, bool back) const {
  for (int f = 0; f < m_frames; ++f)
    t.segment<3>(3 * f) = back ? Eigen::Vector3d(m_rotation[f] * t.segment<3>(3 * f))
                               : Eigen::Vector3d(m_rotation[f].transpose() * t.segment<3>(3 * f));
}

void FrameCorrection::subtract_rotations(const double* v, double* out) const {
  if (empty()) return;
  Eigen::VectorXd t;
  transpose_times(v, t);
  turn(t, false);
  for (int f = 0; f < m_frames; ++f) t.segment<3>(3 * f) = m_inv_j[f] * t.segment<3>(3 * f);
  turn(t, true);
  std::vector<double> u(m_work.size(), 0.0);
  add_times(t, u.data());
  for (size_t k = 0; k < u.size(); ++k) out[k] -= u[k];
}

}  // namespace medspring
