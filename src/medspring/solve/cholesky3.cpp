#include "medspring/solve/cholesky3.hpp"

#include <iostream>  // before Eigen's METIS support, which reports errors on std::cerr

#include <Eigen/MetisSupport>
#include <Eigen/SparseCholesky>
#include <algorithm>

namespace medspring {

namespace {

// Below this many nonzeros a second thread costs more (waking it, twice per solve) than it saves.
constexpr long kParallelNonzeros = 150000;

// factor(keep_order): S's own order is kept while its factor has at most this many times
// METIS's nonzeros.
constexpr double kKeptOrderFill = 1.25;

}  // namespace

// A plain triangular pass: forward, L by rows in ascending order; backward, L^T by rows (L by
// columns), descending.
MEDSPRING_SIMD_CLONES double triangular_pass(const int* order, int count, int step, TriangleView t,
                                             double* y) {
  fused_triangular_pass(
      order, count, step, t, y, [&](int i) { return load4(y + 4 * static_cast<size_t>(i)); },
      [](int, Lane4) {});
  return 0;
}

bool Cholesky3::factor(const Eigen::SparseMatrix<double>& S, int threads, bool keep_order) {
  // METIS's nested dissection fills 10-30% less than AMD on surface meshes, and its separator
  // tree is what lets threads share the solve.
  Eigen::SimplicialLLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::MetisOrdering<int>> llt(S);
  if (llt.info() != Eigen::Success) return false;
  const Eigen::SparseMatrix<double>* L = &llt.matrixL().nestedExpression();
  Eigen::VectorXi perm = llt.permutationP().indices();
  // S's own order, where it fills little more: the caller's passes then walk its rows in the
  // order they are stored.
  Eigen::SimplicialLLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::NaturalOrdering<int>>
      natural;
  if (keep_order) {
    natural.compute(S);
    if (natural.info() == Eigen::Success &&
        natural.matrixL().nestedExpression().nonZeros() <= kKeptOrderFill * L->nonZeros()) {
      L = &natural.matrixL().nestedExpression();
      perm = Eigen::VectorXi::LinSpaced(S.rows(), 0, static_cast<int>(S.rows()) - 1);
    }
  }
  m_n = static_cast<int>(S.rows());
  m_col_start.assign(m_n + 1, 0);
  m_col_row.clear();
  m_col_value.clear();
  m_inv_diag.assign(m_n, 0);
  std::vector<int> row_count(m_n + 1, 0);
  for (int j = 0; j < m_n; ++j) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(*L, j); it; ++it) {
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
  m_perm.assign(perm.data(), perm.data() + m_n);
  m_work.assign(4 * static_cast<size_t>(m_n), 0.0);
  m_threads = 0;  // no plan yet
  set_threads(threads);
  return true;
}

bool Cholesky3::splits() const {
  return nonzeros() >= kParallelNonzeros;
}

void Cholesky3::set_threads(int threads) {
  const int t = splits() ? std::max(1, threads) : 1;
  if (t != m_threads) plan_threads(t);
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
  const auto lighter = [&](int a, int b) {
    return work[a] < work[b] || (work[a] == work[b] && a < b);
  };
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
    if (owner[j] >= 0)
      m_thread_columns[owner[j]].push_back(j);
    else
      m_top_columns.push_back(j);
  }
}

void Cholesky3::solve_in_order(double* y) const {
  const auto pass = [&](const int* order, int count, int step, TriangleView t) {
    return triangular_pass(order, count, step, t, y);
  };
  forward(pass);
  backward(pass);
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
  solve_in_order(y);
  for (int i = 0; i < m_n; ++i) {
    const int p = m_perm[i];
    b[3 * i] = y[4 * p];
    b[3 * i + 1] = y[4 * p + 1];
    b[3 * i + 2] = y[4 * p + 2];
  }
}

}  // namespace medspring
