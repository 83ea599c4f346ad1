#pragma once
// A sparse Cholesky factor solved for three right-hand sides at once (x, y, z of each point
// side by side), so each nonzero of L is read once per pass instead of three times (internal
// to the solve module). Factorization is Eigen's SimplicialLLT with METIS ordering.

#include <Eigen/Sparse>
#include <vector>

namespace medspring {

class Cholesky3 {
 public:
  /// Factors S (symmetric positive definite). Returns false if it is not.
  bool factor(const Eigen::SparseMatrix<double>& S);
  /// Solves S X = B in place for B stored as n rows of (x, y, z).
  void solve(double* b) const;
  int rows() const { return m_n; }
  long nonzeros() const { return static_cast<long>(m_values.size()); }

 private:
  int m_n = 0;
  std::vector<int> m_start, m_row, m_perm;  // L's columns (diagonal first), permutation
  std::vector<double> m_values, m_inv_diag;
  mutable std::vector<double> m_work;
};

}  // namespace medspring
