#include "solve/cholesky3.hpp"

#include <Eigen/SparseCholesky>
#include <algorithm>
#include <iostream>  // Eigen's METIS support reports errors on std::cerr
#include <Eigen/MetisSupport>

namespace medspring {

namespace {

// Below this many nonzeros a second thread costs more (waking it, twice per solve) than it saves.
constexpr long kParallelNonzeros = 150000;

// One triangular pass over `count` rows in the given order: y_i = (y_i - sum_k L_ik y_k) / L_ii,
// with (start, index, value) the off-diagonal entries of row i of the triangle being solved.
// Forward it is L by rows in ascending order; backward, L^T by rows (L by columns), descending.
#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)
__attribute__((target_clones("avx2", "default")))
#endif
void triangular_pass(const int* order, int count, int step, const int* start, const int* index, const float* value,
                     const double* inv_diag, double* y) {
  for (int c = 0; c < count; ++c) {
    const int i = order[step > 0 ? c : count - 1 - c];
    double acc[4] = {y[4 * i], y[4 * i + 1], y[4 * i + 2], y[4 * i + 3]};
    for (int k = start[i]; k < start[i + 1]; ++k) {
      const double* yk = y + 4 * index[k];
      const double l = static_cast<double>(value[k]);
      for (int a = 0; a < 4; ++a) acc[a] -= l * yk[a];
    }
    const double d = inv_diag[i];
    for (int a = 0; a < 4; ++a) y[4 * i + a] = acc[a] * d;
  }
}

}  // namespace

bool Cholesky3::factor(const Eigen::SparseMatrix<double>& S, int threads) {
  // METIS's nested dissection fills 10-30% less than AMD on surface meshes, and its separator
  // tree is what lets threads share the solve.
  Eigen::SimplicialLLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::MetisOrdering<int>> llt(S);
  if (llt.info() != Eigen::Success) return false;
  m_n = static_cast<int>(S.rows());
  const Eigen::SparseMatrix<double>& L = llt.matrixL().nestedExpression();
  m_col_start.assign(m_n + 1, 0);
  m_col_row.clear();
  m_col_value.clear();
  m_inv_diag.assign(m_n, 0);
  std::vector<int> row_count(m_n + 1, 0);
  for (int j = 0; j < m_n; ++j) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(L, j); it; ++it) {
      if (it.row() == j) {
        m_inv_diag[j] = 1.0 / it.value();
      } else if (it.row() > j) {
        m_col_row.push_back(static_cast<int>(it.row()));
        m_col_value.push_back(static_cast<float>(it.value()));
        ++row_count[it.row() + 1];
      }
    }
    m_col_start[j + 1] = static_cast<int>(m_col_row.size());
  }
  // The same entries by rows, for the forward pass; columns ascending within each row.
  m_row_start.assign(m_n + 1, 0);
  for (int i = 0; i < m_n; ++i) m_row_start[i + 1] = m_row_start[i] + row_count[i + 1];
  m_row_col.assign(m_col_row.size(), 0);
  m_row_value.assign(m_col_row.size(), 0.f);
  std::vector<int> fill(m_row_start.begin(), m_row_start.end() - 1);
  for (int j = 0; j < m_n; ++j)
    for (int k = m_col_start[j]; k < m_col_start[j + 1]; ++k) {
      const int at = fill[m_col_row[k]]++;
      m_row_col[at] = j;
      m_row_value[at] = m_col_value[k];
    }
  // L L^T = P S P^T: with sigma = P's indices, (P b)[sigma(i)] = b[i].
  m_perm.assign(llt.permutationP().indices().data(), llt.permutationP().indices().data() + m_n);
  m_work.assign(4 * static_cast<size_t>(m_n), 0.0);
  plan_threads(nonzeros() >= kParallelNonzeros ? std::max(1, threads) : 1);
  return true;
}

void Cholesky3::plan_threads(int threads) {
  m_threads = threads;
  m_thread_columns.assign(threads, {});
  m_top_columns.clear();
  // Elimination tree: a column's parent is the first row below the diagonal in it.
  std::vector<int> parent(m_n, -1);
  std::vector<std::vector<int>> children(m_n);
  std::vector<long> work(m_n, 0);
  std::vector<int> roots;
  for (int j = 0; j < m_n; ++j) {
    work[j] += 1 + (m_col_start[j + 1] - m_col_start[j]) + (m_row_start[j + 1] - m_row_start[j]);
    if (m_col_start[j + 1] > m_col_start[j]) {
      parent[j] = m_col_row[m_col_start[j]];
      children[parent[j]].push_back(j);
      work[parent[j]] += work[j];  // children come before parents
    } else {
      roots.push_back(j);
    }
  }
  long total = 0;
  for (int r : roots) total += work[r];
  // Split the heaviest subtree at its root until every piece is a small share of the work;
  // the roots split off (the separators) are solved by one thread.
  std::vector<int> pieces = roots;
  std::vector<char> is_top(m_n, 0);
  const auto lighter = [&](int a, int b) { return work[a] < work[b] || (work[a] == work[b] && a < b); };
  if (threads > 1) {
    std::make_heap(pieces.begin(), pieces.end(), lighter);
    while (!pieces.empty() && work[pieces.front()] * 4 * threads > total) {
      std::pop_heap(pieces.begin(), pieces.end(), lighter);
      const int c = pieces.back();
      pieces.pop_back();
      is_top[c] = 1;
      for (int ch : children[c]) {
        pieces.push_back(ch);
        std::push_heap(pieces.begin(), pieces.end(), lighter);
      }
    }
  }
  // Heaviest first to the least loaded thread.
  std::sort(pieces.begin(), pieces.end(), [&](int a, int b) { return lighter(b, a); });
  std::vector<long> load(threads, 0);
  std::vector<int> owner(m_n, -1);
  for (int p : pieces) {
    const int t = static_cast<int>(std::min_element(load.begin(), load.end()) - load.begin());
    load[t] += work[p];
    std::vector<int> stack{p};
    while (!stack.empty()) {
      const int c = stack.back();
      stack.pop_back();
      owner[c] = t;
      for (int ch : children[c]) stack.push_back(ch);
    }
  }
  for (int j = 0; j < m_n; ++j) {
    if (owner[j] >= 0) m_thread_columns[owner[j]].push_back(j);
    else m_top_columns.push_back(j);
  }
}

void Cholesky3::solve(double* b) const {
  double* y = m_work.data();
  for (int i = 0; i < m_n; ++i) {
    const int p = m_perm[i];
    y[4 * p] = b[3 * i];
    y[4 * p + 1] = b[3 * i + 1];
    y[4 * p + 2] = b[3 * i + 2];
    y[4 * p + 3] = 0.0;
  }
  // Forward, L y' = y: a row needs only its own subtree, so the pieces go side by side, then
  // the separators above them.
  const auto pass = [&](const std::vector<int>& cols, int step, bool forward) {
    if (forward)
      triangular_pass(cols.data(), static_cast<int>(cols.size()), step, m_row_start.data(), m_row_col.data(),
                      m_row_value.data(), m_inv_diag.data(), y);
    else
      triangular_pass(cols.data(), static_cast<int>(cols.size()), step, m_col_start.data(), m_col_row.data(),
                      m_col_value.data(), m_inv_diag.data(), y);
  };
  // The subtrees over threads; with one, without entering OpenMP (even `if (false)` starts a
  // team of one, a runtime call that small factors solved every iteration notice).
  const auto subtrees = [&](int step, bool forward) {
    if (m_threads < 2) {
      for (const std::vector<int>& cols : m_thread_columns) pass(cols, step, forward);
      return;
    }
#pragma omp parallel for schedule(static, 1) num_threads(m_threads)
    for (int t = 0; t < m_threads; ++t) pass(m_thread_columns[t], step, forward);
  };
  subtrees(1, true);
  pass(m_top_columns, 1, true);
  // Backward, L^T z = y': a column needs only its ancestors, so the separators go first.
  pass(m_top_columns, -1, false);
  subtrees(-1, false);
  for (int i = 0; i < m_n; ++i) {
    const int p = m_perm[i];
    b[3 * i] = y[4 * p];
    b[3 * i + 1] = y[4 * p + 1];
    b[3 * i + 2] = y[4 * p + 2];
  }
}

}  // namespace medspring
