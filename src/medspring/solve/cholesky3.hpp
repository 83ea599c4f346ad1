#pragma once
// A sparse Cholesky factor solved for three right-hand sides at once (x, y, z of each point,
// padded to four so each update is one vector operation), so each nonzero of L is read once
// per pass instead of three times (internal to the solve module). Factorization is Eigen's
// SimplicialLLT with METIS ordering (or the matrix's own, where a caller asks and it fills
// little more). The solve streams L from memory on every call, so L's
// entries are kept in single precision (sums run in double): a third less traffic. Callers
// solve for small corrections (the projective solver for the step's motion, not positions),
// so float's relative error lands on the correction only.
//
// Both triangular passes gather (rows of L forward, columns backward), so no pass scatters
// writes, and METIS's nested dissection splits the elimination tree into independent subtrees
// that threads solve side by side, with the separators above them solved by one thread. Every
// row's sum runs in the same order whatever the thread count: results are bit-identical.

#include <Eigen/Sparse>
#include <algorithm>
#include <vector>

#include "medspring/solve/simd.hpp"

namespace medspring {

/// One triangle of a factor, row by row: row i's off-diagonal entries are value[start[i]] ..
/// value[start[i + 1] - 1] at rows index[...], and its diagonal is 1 / inv_diag[i].
struct TriangleView {
  const int* start;
  const int* index;
  const float* value;
  const double* inv_diag;
};

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
/// One triangular pass over `count` rows of `order` (ascending for step > 0, else descending),
/// on y, 4 doubles a row: y_i = (rhs(i) - sum_k T_ik y_k) / T_ii, then done(i, y_i). Callers fuse
/// their own per-row work into the pass this way (the right-hand side made as the pass reaches
/// it, the result used as soon as it is final) instead of passes of their own over the rows.
/// Always inlined, so the caller's vector clone compiles it.
template <class Rhs, class Done>
__attribute__((always_inline)) inline void fused_triangular_pass(const int* order, int count,
                                                                 int step, TriangleView t,
                                                                 double* y, const Rhs& rhs,
                                                                 const Done& done) {
  for (int c = 0; c < count; ++c) {
    const int i = order[step > 0 ? c : count - 1 - c];
    Lane4 acc = rhs(i);
    for (int k = t.start[i]; k < t.start[i + 1]; ++k)
      acc -= static_cast<double>(t.value[k]) * load4(y + 4 * t.index[k]);
    acc *= t.inv_diag[i];
    store4(y + 4 * static_cast<size_t>(i), acc);
    done(i, acc);
  }
}
#pragma GCC diagnostic pop

/// fused_triangular_pass with nothing added (y's rows are their own right-hand sides); returns 0.
double triangular_pass(const int* order, int count, int step, TriangleView t, double* y);

class Cholesky3 {
 public:
  /// Factors S (symmetric positive definite, lower part read). False if it is not.
  /// `threads` sets how many subtrees solve() works on at once. With `keep_order`, S's own row
  /// order is kept where it fills not much more than METIS's (order() is then the identity).
  bool factor(const Eigen::SparseMatrix<double>& S, int threads = 1, bool keep_order = false);
  /// Solves S X = B in place for B stored as n rows of (x, y, z).
  void solve(double* b) const;
  int rows() const { return m_n; }

  /// For callers that keep vectors in the factor's order, 4 doubles a row (L L^T = Perm S Perm^T):
  /// S's row r is the factor's row order()[r].
  const std::vector<int>& order() const { return m_perm; }
  /// L y = b in the factor's order, with the caller's work fused in: `pass(rows, count, step,
  /// triangle)` runs fused_triangular_pass over each piece of the rows in turn (whole subtrees
  /// side by side on threads, then the separators above them) and returns a number; the result
  /// is the largest of them. Pieces share no rows, so per-row work in `pass` may write freely.
  template <class Pass>
  double forward(const Pass& pass) const {
    const double subtrees = pieces(pass, 1, lower_by_rows());
    return std::max(subtrees, pass(m_top_columns.data(), static_cast<int>(m_top_columns.size()), 1,
                                   lower_by_rows()));
  }
  /// L^T y = b likewise: the separators first, then the subtrees.
  template <class Pass>
  double backward(const Pass& pass) const {
    const double top =
        pass(m_top_columns.data(), static_cast<int>(m_top_columns.size()), -1, lower_by_columns());
    return std::max(top, pieces(pass, -1, lower_by_columns()));
  }
  /// forward() and backward() without added work, on y (4 doubles a row, the factor's order).
  void solve_in_order(double* y) const;
  long nonzeros() const { return static_cast<long>(m_col_value.size()); }
  /// Whether the factor is large enough for solve() to split over threads.
  bool splits() const;
  /// The threads solve() works on from now on (the same bits whatever the count).
  void set_threads(int threads);

 private:
  void plan_threads(int threads);
  TriangleView lower_by_rows() const {
    return {m_row_start.data(), m_row_col.data(), m_row_value.data(), m_inv_diag.data()};
  }
  TriangleView lower_by_columns() const {
    return {m_col_start.data(), m_col_row.data(), m_col_value.data(), m_inv_diag.data()};
  }
  // The subtrees' pieces, one a thread; with one, without entering OpenMP (even `if (false)`
  // starts a team of one, a runtime call that small factors solved every iteration notice).
  template <class Pass>
  double pieces(const Pass& pass, int step, TriangleView t) const {
    double result = 0;
    if (m_threads < 2) {
      for (const std::vector<int>& cols : m_thread_columns)
        result = std::max(result, pass(cols.data(), static_cast<int>(cols.size()), step, t));
      return result;
    }
    const int threads = m_threads;
#pragma omp parallel for schedule(static, 1) num_threads(threads) reduction(max : result)
    for (int k = 0; k < threads; ++k)
      result = std::max(result, pass(m_thread_columns[k].data(),
                                     static_cast<int>(m_thread_columns[k].size()), step, t));
    return result;
  }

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
  mutable Buffer4 m_work;  // 4 per row
};

}  // namespace medspring
