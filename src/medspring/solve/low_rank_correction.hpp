#pragma once
// The low-rank part of the projective solver's sweep preconditioner (internal to the solve
// module): the clusters' rotations and the volume term, both taken into P's solve by Woodbury's
// identity.
//
// A clustered spring pulls its vector d toward R d0, R its cluster's rotation, which the local step
// fits to the springs. The global step's matrix takes each clustered spring as k A^T A, so it also
// resists turning a cluster with its points rigidly, which costs the model nothing: R turns with
// them. With spokes far stiffer than the surface, those modes (3 per cluster) contract at about
// mass / spoke stiffness per iteration: left in the preconditioner, they hold the sweep's rho
// near 0.9.
//
// Linearised at rest, eliminating each cluster's rotation angles theta from
//   E = sum 1/2 k |d - (I + [theta]x) d0|^2
// gives the springs' Hessian k A^T A - U J^-1 U^T, with per cluster
//   J = sum k (|d0|^2 I - d0 d0^T),   U = sum k A^T [d0]x   (3n x 3).
// The volume term adds coef u u^T (u = dV/dx at rest). So the preconditioner is
//   A = P + V G V^T,   V = [U u],   G = diag(-J^-1, coef),
// and Woodbury's identity solves it with P's factor:
//   A^-1 r = y + P^-1 V s,   y = P^-1 r,   s = M^-1 V^T y,
//   M = -(G^-1 + V^T P^-1 V) = [[C, b], [b^T, d]],   C = J - U^T P^-1 U,   b = -U^T w,
//   d = -1/coef - u^T w,   w = P^-1 u,
// C small (3 x clusters) and kept inverted, dense, and M^-1 by C's Schur complement.
// Where the clusters have turned by R_f, their d0 are R_f d0: U's blocks become [R_f c]x, J's
// R_f J R_f^T, and C's blocks R_f C_fg R_g^T up to R_f^T R_g ~ I between clusters (exact within
// one). So U takes the turned c, C, built at rest, is applied in each cluster's rest axes, and b
// (u does not turn) is taken afresh with the turned U. Without this a large deformation (the
// kidney's global force) makes the sweep blow up.
//
// Vectors are laid out 4 doubles a row in a given order of P's rows (the sweep uses its factor's,
// Cholesky3::order()), so the sweep fuses these products into its triangular passes.

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <vector>

#include "medspring/model/spring_model.hpp"
#include "medspring/solve/simd.hpp"

namespace medspring {

class LowRankCorrection {
 public:
  /// For P over the rows `row` maps points to (-1: a fixed point, left out), with P's row r at
  /// row order[r] of the layout: the clustered springs `include` accepts (those whose k A^T A is in
  /// P) and the volume term coef u u^T (u 3 per P row; coef 0 leaves it out). False, and empty,
  /// where there is neither, or where J - U^T P^-1 U is not positive definite (A would not be).
  template <class Include>
  bool build(const SpringModel& model, const std::vector<int>& row, int rows,
             const Eigen::SparseMatrix<double>& P, const std::vector<int>& order,
             const Include& include, const std::vector<double>& volume_u, double volume_coef) {
    std::vector<const Spring*> clustered;
    for (const Spring& s : model.springs)
      if (s.cluster >= 0 && include(s)) clustered.push_back(&s);
    return build(model.clusters, clustered, row, rows, P, order, volume_u, volume_coef);
  }
  bool empty() const { return size() == 0; }

  /// The clusters' rotations R_f for the products that follow (built at rest: identities).
  void set_rotations(const std::vector<Eigen::Matrix3d>& R);
  /// From y = P^-1 r (laid out): s = M^-1 V^T y, the clusters' parts turned, for row_term().
  void set_coefficients(const double* y4) const;
  /// The rows of V s, s as set_coefficients() left it, for row_term(): raw pointers, so a
  /// kernel's stores are not taken to alias them.
  struct Rows {
    const int* start;     // pairs row by row
    const int* cluster;   // each pair's cluster
    const double* skew4;  // each pair's [R c]x, by columns
    const double* s4;     // s per cluster (turned)
    const double* u4;     // u laid out, or null
    double s_volume;
  };
  Rows rows() const {
    return {m_row_start.data(),
            m_pair_cluster.data(),
            m_pair_skew4.data(),
            m_s4.data(),
            m_volume_u4.empty() ? nullptr : m_volume_u4.data(),
            m_s_volume};
  }
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
  /// Row p (of the layout) of V s: the right-hand side of the correction's own solve, P^-1 V s.
  /// Inlined into the caller's vector clone.
  __attribute__((always_inline)) static Lane4 row_term(const Rows& r, int p) {
    Lane4 sum = r.u4 ? r.s_volume * load4(r.u4 + 4 * static_cast<size_t>(p)) : Lane4{0, 0, 0, 0};
    for (int k = r.start[p]; k < r.start[p + 1]; ++k) {
      const double* sf = r.s4 + 4 * static_cast<size_t>(r.cluster[k]);
      const double* col = r.skew4 + 12 * static_cast<size_t>(k);
      sum += sf[0] * load4(col) + sf[1] * load4(col + 4) + sf[2] * load4(col + 8);
    }
    return sum;
  }
#pragma GCC diagnostic pop

  /// A^-1 r in place, r 3 per P row, with `solve_p` solving P in place on vectors laid out
  /// (4 per row). Slow: for the sweep's spectrum and the tests.
  template <class SolveP>
  void solve(double* r3, const SolveP& solve_p) const {
    std::vector<double> y4 = to_layout(r3);
    solve_p(y4.data());
    if (!empty()) {
      set_coefficients(y4.data());
      std::vector<double> v4 = row_terms();
      solve_p(v4.data());
      for (size_t k = 0; k < y4.size(); ++k) y4[k] += v4[k];
    }
    from_layout(y4, r3);
  }
  /// out += (A - P) v = (-U J^-1 U^T + coef u u^T) v for v and out 3 per P row.
  void add_product(const double* v3, double* out3) const;

 private:
  bool build(int clusters, const std::vector<const Spring*>& clustered, const std::vector<int>& row,
             int rows, const Eigen::SparseMatrix<double>& P, const std::vector<int>& order,
             const std::vector<double>& volume_u, double volume_coef);
  void lay_out_volume(const std::vector<double>& volume_u, double volume_coef,
                      const Eigen::MatrixXd& W, int m);
  void order_pairs_by_row(const std::vector<int>& pair_row);  // and m_row_start
  // t = V^T y, the clusters' parts in their rest axes (where M and J were built).
  void transpose_times(const double* y4, Eigen::VectorXd& t) const;
  // V s laid out, every row's row_term(), s as last set.
  std::vector<double> row_terms() const;
  // b, q = C^-1 b and M's Schur complement d - b . q for the rotations set.
  void set_cross_terms();
  std::vector<double> to_layout(const double* v3) const;
  void from_layout(const std::vector<double>& v4, double* v3) const;

  int m_clusters = 0, m_rows = 0;
  // M's size: 3 per cluster, and 1 for the volume term (0: empty).
  int size() const {
    return 3 * m_clusters + (m_volume_u4.empty() ? 0 : 1);
  }
  std::vector<int> m_order;  // P's row -> the layout's row
  // U by (row, cluster) pairs: the block [c]x, c = sum over the pair's springs of k w d0. The
  // pairs run row by row of the layout (row r's are m_row_start[r] .. m_row_start[r + 1] - 1).
  std::vector<int> m_row_start, m_pair_cluster;
  std::vector<Eigen::Vector3d> m_pair_c;  // c (packed: 3 doubles each)
  // Per pair the block [R_f c]x by columns, 3 Lane4s (12 doubles): U s and U^T y are then three
  // vector products a pair ([c]x^T = -[c]x).
  Buffer4 m_pair_skew4;
  std::vector<Eigen::Matrix3d> m_rotation;
  Buffer4 m_rotation4;  // R_f by columns, 12 doubles a cluster (the fourth lanes zero)
  std::vector<Eigen::Matrix3d> m_inv_j;  // J^-1 per cluster
  Buffer4 m_volume_u4, m_volume_w4;      // u and w = P^-1 u laid out (empty: no volume term)
  double m_volume_coef = 0, m_volume_d = 0;
  Eigen::VectorXd m_q;  // C^-1 b, for the rotations set
  double m_schur = 0;   // d - b . q
  // C^-1, dense: C is small and a product with it runs in vector lanes, where a factor's two
  // triangular solves run one row after another.
  Eigen::MatrixXd m_inv_c;
  mutable Buffer4 m_t4, m_s4;        // U^T y and s, 4 per cluster
  mutable Buffer4 m_sums;            // U^T y's four running sums, 16 per cluster
  mutable double m_s_volume = 0;     // s's volume part
  mutable Eigen::VectorXd m_t, m_s;  // V^T y and M^-1 of it, kept so the sweep allocates nothing
};

}  // namespace medspring
