#include "solve/cholesky3.hpp"

#include <Eigen/SparseCholesky>
#include <iostream>  // Eigen's METIS support reports errors on std::cerr
#include <Eigen/MetisSupport>

namespace medspring {

bool Cholesky3::factor(const Eigen::SparseMatrix<double>& S) {
  // METIS's nested dissection fills 10-30% less than AMD on surface meshes.
  Eigen::SimplicialLLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::MetisOrdering<int>> llt(S);
  if (llt.info() != Eigen::Success) return false;
  m_n = static_cast<int>(S.rows());
  const Eigen::SparseMatrix<double>& L = llt.matrixL().nestedExpression();
  m_start.assign(m_n + 1, 0);
  m_row.clear();
  m_values.clear();
  m_inv_diag.assign(m_n, 0);
  // Keep the strictly lower part per column; the diagonal goes to its own array.
  for (int j = 0; j < m_n; ++j) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(L, j); it; ++it) {
      if (it.row() == j) {
        m_inv_diag[j] = 1.0 / it.value();
      } else if (it.row() > j) {
        m_row.push_back(static_cast<int>(it.row()));
        m_values.push_back(it.value());
      }
    }
    m_start[j + 1] = static_cast<int>(m_row.size());
  }
  // L L^T = P S P^T: with sigma = P's indices, (P b)[sigma(i)] = b[i].
  m_perm.assign(llt.permutationP().indices().data(), llt.permutationP().indices().data() + m_n);
  m_work.assign(3 * static_cast<size_t>(m_n), 0.0);
  return true;
}

void Cholesky3::solve(double* b) const {
  double* y = m_work.data();
  for (int i = 0; i < m_n; ++i) {
    const int p = m_perm[i];
    y[3 * p] = b[3 * i];
    y[3 * p + 1] = b[3 * i + 1];
    y[3 * p + 2] = b[3 * i + 2];
  }
  // Forward: L y' = y.
  for (int j = 0; j < m_n; ++j) {
    double* yj = y + 3 * j;
    const double d = m_inv_diag[j];
    yj[0] *= d;
    yj[1] *= d;
    yj[2] *= d;
    const double a = yj[0], c = yj[1], e = yj[2];
    for (int k = m_start[j]; k < m_start[j + 1]; ++k) {
      double* yi = y + 3 * m_row[k];
      const double l = m_values[k];
      yi[0] -= l * a;
      yi[1] -= l * c;
      yi[2] -= l * e;
    }
  }
  // Backward: L^T z = y'.
  for (int j = m_n - 1; j >= 0; --j) {
    double a = y[3 * j], c = y[3 * j + 1], e = y[3 * j + 2];
    for (int k = m_start[j]; k < m_start[j + 1]; ++k) {
      const double* yi = y + 3 * m_row[k];
      const double l = m_values[k];
      a -= l * yi[0];
      c -= l * yi[1];
      e -= l * yi[2];
    }
    const double d = m_inv_diag[j];
    y[3 * j] = a * d;
    y[3 * j + 1] = c * d;
    y[3 * j + 2] = e * d;
  }
  for (int i = 0; i < m_n; ++i) {
    const int p = m_perm[i];
    b[3 * i] = y[3 * p];
    b[3 * i + 1] = y[3 * p + 1];
    b[3 * i + 2] = y[3 * p + 2];
  }
}

}  // namespace medspring
