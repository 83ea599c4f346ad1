#pragma once
// The frames' rotations in the projective solver's interior preconditioner (internal to the
// solve module).
//
// A framed spring pulls its vector d toward R d0, R its frame's rotation, which the local step
// fits to the springs. The global step's matrix takes each framed spring as k A^T A, so it also
// resists turning a frame with its points rigidly, which costs the model nothing: R turns with
// them. With spokes far stiffer than the surface, those modes (3 per frame) contract at about
// mass / spoke stiffness per iteration, and they held the kidney hybrid's sweep at rho 0.88.
//
// Linearised at rest, eliminating each frame's rotation angles theta from
//   E = sum 1/2 k |d - (I + [theta]x) d0|^2
// gives the springs' Hessian k A^T A - U J^-1 U^T, with per frame
//   J = sum k (|d0|^2 I - d0 d0^T),   U = sum k A^T [d0]x   (3n x 3).
// The preconditioner becomes A = P - U J^-1 U^T, solved with P's factor by Woodbury's identity:
//   A^-1 r = P^-1 r + P^-1 U C^-1 U^T P^-1 r,   C = J - U^T P^-1 U   (3 x frames, dense).
// Where the frames have turned by R_f, their d0 are R_f d0: U's blocks become [R_f c]x, J's
// R_f J R_f^T, and C's blocks R_f C_fg R_g^T up to R_f^T R_g ~ I between frames (exact within
// one). So U takes the turned c, and J and C, built at rest, are applied in each frame's rest
// axes. Without this a large deformation (the kidney's global force) made the sweep blow up.

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <vector>

#include "model/spring_model.hpp"
#include "solve/simd.hpp"

namespace medspring {

class FrameCorrection {
 public:
  /// For P over the rows `row` maps points to (-1: a fixed point, left out), taking the framed
  /// springs `include` accepts (those whose k A^T A is in P). False, and empty, where the
  /// model has no such frame or C is not positive definite (A would not be).
  template <class Include>
  bool build(const SpringModel& model, const std::vector<int>& row, int rows, const Eigen::SparseMatrix<double>& P,
             const Include& include) {
    std::vector<const Spring*> framed;
    for (const Spring& s : model.springs)
      if (s.frame >= 0 && include(s)) framed.push_back(&s);
    return build(model.frames, framed, row, rows, P);
  }
  bool empty() const { return m_frames == 0; }

  /// The frames' rotations R_f for the products that follow (built at rest: identities).
  void set_rotations(const std::vector<Eigen::Matrix3d>& R);
  /// y = P^-1 r (3 per row) in place -> A^-1 r; `solve_p` solves with P in place.
  template <class SolveP>
  void correct(double* y, const SolveP& solve_p) const {
    if (!correction(y, m_work.data(), solve_p)) return;
    for (size_t k = 0; k < m_work.size(); ++k) y[k] += m_work[k];
  }
  /// correct()'s term on its own, for callers that fold the sum into a pass of their own:
  /// out = A^-1 r - P^-1 r (3 per row) from y = P^-1 r. False, writing nothing, when empty.
  template <class SolveP>
  bool correction(const double* y, double* out, const SolveP& solve_p) const {
    if (empty()) return false;
    transpose_times(y, m_t);  // into the frames' rest axes
    m_s.noalias() = m_inv_capacitance * m_t;
    turn_back(m_s);
    set_times(m_s, out);
    solve_p(out);
    return true;
  }
  /// out -= U J^-1 U^T v (3 per row): A's product is P's plus this.
  void subtract_rotations(const double* v, double* out) const;

 private:
  bool build(int frames, const std::vector<const Spring*>& framed, const std::vector<int>& row, int rows,
             const Eigen::SparseMatrix<double>& P);
  // t = R^T U^T y per frame (into the frame's rest axes, where C and J were built), with the
  // turned frames' U (blocks [R c]x); and out = U s, every row written.
  void transpose_times(const double* y, Eigen::VectorXd& t) const;
  void set_times(const Eigen::VectorXd& s, double* out) const;
  // Per frame, s -> R s (out of the frame's rest axes).
  void turn_back(Eigen::VectorXd& s) const;

  int m_frames = 0;
  // U by (row, frame) pairs: the block [c]x, c = sum over the pair's springs of k w d0. The
  // pairs run frame by frame (m_frame_start), so U^T y sums each frame in registers; a second
  // order runs row by row (m_row_start: every row of P, even one without pairs), so U s writes
  // each row once.
  std::vector<int> m_pair_row, m_pair_frame, m_frame_start;
  std::vector<int> m_row_start, m_row_pair;  // pairs (indices) row by row
  std::vector<Eigen::Vector3d> m_pair_c;  // c
  // Per pair the block [R_f c]x by columns, 3 Lane4s (12 doubles): U s and U^T y are then three
  // vector products a pair ([c]x^T = -[c]x).
  Buffer4 m_pair_skew4;
  std::vector<Eigen::Matrix3d> m_rotation;
  std::vector<Eigen::Matrix3d> m_inv_j;  // J^-1 per frame
  // C^-1, dense: C is small (3 x frames) and a product with it runs in vector lanes, where a
  // factor's two triangular solves run one row after another.
  Eigen::MatrixXd m_inv_capacitance;
  mutable std::vector<double> m_work;
  mutable Buffer4 m_t4, m_s4;        // U^T y and s, 4 per frame
  mutable Eigen::VectorXd m_t, m_s;  // correct()'s U^T y and C^-1 of it, kept so it allocates nothing
};

}  // namespace medspring
