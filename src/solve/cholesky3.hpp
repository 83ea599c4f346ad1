#pragma once
// A sparse Cholesky factor solved for three right-hand sides at once (x, y, z of each point,
// padded to four so each update is one vector operation), so each nonzero of L is read once
// per pass instead of three times (internal to the solve module). Factorization is Eigen's
// SimplicialLLT with METIS ordering. The solve streams L from memory on every call, so L's
// entries are kept in single precision (sums run in double): a third less traffic. Callers
// solve for small corrections (the projective solver for the step's motion, not positions),
// so float's relative error lands on the correction only.
//
// Both triangular passes gather (rows of L forward, columns backward), so no pass scatters
// writes, and METIS's nested dissection splits the elimination tree into independent subtrees
// that threads solve side by side, with the separators above them solved by one thread. Every
// row's sum runs in the same order whatever the thread count: results are bit-identical.

#include <Eigen/Sparse>
#include <vector>

namespace medspring {

class Cholesky3 {
 public:
  /// Factors S (symmetric positive definite, lower part read). False if it is not.
  /// `threads` sets how many subtrees solve() works on at once.
  bool factor(const Eigen::SparseMatrix<double>& S, int threads = 1);
  /// Solves S X = B in place for B stored as n rows of (x, y, z).
  void solve(double* b) const;
  int rows() const { return m_n; }
  long nonzeros() const { return static_cast<long>(m_col_value.size()); }

 private:
  void plan_threads(int threads);

  int m_n = 0;
  int m_threads = 1;
  std::vector<int> m_col_start, m_col_row;  // strictly lower L by columns (backward pass)
  std::vector<float> m_col_value;
  std::vector<int> m_row_start, m_row_col;  // the same by rows (forward pass)
  std::vector<float> m_row_value;
  std::vector<double> m_inv_diag;
  std::vector<int> m_perm;
  // Columns each thread owns (whole subtrees, ascending) and the rest (separators, ascending).
  std::vector<std::vector<int>> m_thread_columns;
  std::vector<int> m_top_columns;
  mutable std::vector<double> m_work;  // 4 per row
};

}  // namespace medspring
