#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>
#include <tuple>

#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"
#include "medspring/model/spring_forces.hpp"
#include "medspring/solve/low_rank_correction.hpp"
#include "medspring/solve/simd.hpp"
#include "medspring/solve/solvers_impl.hpp"

namespace medspring {

namespace {

// The tolerance's motion scale never drops below this fraction of the organ's size: an organ
// settling to rest moves ever less a step, and an update below a fraction of no motion would
// take every iteration to resolve motions of nanometres.
constexpr double kMotionFloor = 1e-5;

// The first guess carries the last step's acceleration on only where the step resolves the
// motion: where it changed the velocity by at most this fraction of it. A step long against
// the springs' periods (implicit Euler damps them in one step) or a sudden load changes it
// by more, and carrying that on overshoots into states the iterations cannot bring back.
// Likewise the acceleration's own change is carried on only where it was at most this
// fraction of the acceleration.
constexpr double kCarryLimit = 0.5;

// What the first guess x + dt v + dt^2 a adds (SimState::acceleration): no a, the last step's,
// or, where `extrapolate`, its extrapolation 2 a - a_earlier (the step's acceleration then
// misses only the change of its change). `speed` is |v|. Only the sweep extrapolates: the
// direct step's matrix resists turning a cluster with its points (the sweep's takes that out), so
// it resolves the guess's error slowly in those modes, and extrapolating the acceleration of
// steps it left unconverged costs it more iterations than it saves.
enum class Carry { None, Last, Extrapolated };
Carry carry_on(const SimState& s, double dt, double speed, bool extrapolate) {
  const Eigen::Index n = s.v.size();
  if (s.acceleration.size() != n || !(dt * s.acceleration.norm() <= kCarryLimit * speed))
    return Carry::None;
  if (!extrapolate || s.earlier_acceleration.size() != n) return Carry::Last;
  const double change = (s.acceleration - s.earlier_acceleration).squaredNorm();
  return change <= kCarryLimit * kCarryLimit * s.acceleration.squaredNorm() ? Carry::Extrapolated
                                                                            : Carry::Last;
}

// Component k of the acceleration that `carry` adds.
inline double carried(const SimState& s, Carry carry, Eigen::Index k) {
  return carry == Carry::None   ? 0.0
         : carry == Carry::Last ? s.acceleration[k]
                                : 2 * s.acceleration[k] - s.earlier_acceleration[k];
}

// GlobalStep::Auto takes Chebyshev up to this spectral radius: at 10 iterations its error then
// stays within a few times the direct solve's (icospheres to 10242 points: rho 0.57-0.94).
constexpr double kAutoRho = 0.95;

// Extreme eigenvalues of P^-1 H, H the Hessian of the step's incremental potential at rest
// (mass, the solver's dampers, exact spring stiffness) and P the sweep's preconditioner (S's
// diagonal, or that plus the stiff interior's springs), by Lanczos in P's inner product (P^-1 H
// is self-adjoint there): only products with P and solves with it. Near a solution the
// local/global iteration with this global step contracts errors by I - gamma P^-1 H, so these
// bound its spectrum. Removing fixed points' rows only narrows the range (eigenvalues interlace).
// `apply` and `solve` act on 3n vectors, (x, y, z) per point.
template <class Apply, class Solve>
std::pair<double, double> sweep_spectrum(const SpringModel& model, double dt, const Apply& apply_p,
                                         const Solve& solve_p) {
  SpringModel iso = model;  // the dampers as the solver takes them
  if (model.damper_mode != DamperMode::AlongSpringEverywhere)
    iso.damper_mode = DamperMode::Isotropic;
  const Eigen::SparseMatrix<double> K = stiffness_matrix(model, model.rest_positions, false);
  const Eigen::SparseMatrix<double> C = damping_matrix(iso, model.rest_positions);
  const int m = static_cast<int>(K.rows());
  Eigen::VectorXd mass(m);
  for (int i = 0; i < m; ++i) mass[i] = model.mass[i / 3] / (dt * dt);
  const Eigen::SparseMatrix<double> H = K + C / dt;
  Eigen::VectorXd
      u;  // the volume term's rank-one part, coef u u^T (stiffness_matrix leaves it out)
  const double coef = volume_rank_one(model, model.rest_positions, u);
  const int steps = std::min(m, 80);
  Eigen::VectorXd q(m), q_prev = Eigen::VectorXd::Zero(m);
  for (int i = 0; i < m; ++i) q[i] = 1.0 + 0.5 * std::sin(0.7 * i);  // deterministic, all modes
  q /= std::sqrt(q.dot(apply_p(q)));
  std::vector<double> alpha, beta;
  double b = 0;
  for (int j = 0; j < steps; ++j) {
    Eigen::VectorXd hq = H * q + mass.cwiseProduct(q);
    if (coef > 0) hq += (coef * u.dot(q)) * u;
    const double a = q.dot(hq);  // <P^-1 H q, q>_P
    Eigen::VectorXd w = hq;
    solve_p(w);
    w -= a * q + b * q_prev;
    alpha.push_back(a);
    b = std::sqrt(std::max(0.0, w.dot(apply_p(w))));
    if (b < 1e-12 * std::abs(a) || j + 1 == steps) break;
    beta.push_back(b);
    q_prev = q;
    q = w / b;
  }
  Eigen::VectorXd d = Eigen::Map<Eigen::VectorXd>(alpha.data(), alpha.size());
  Eigen::VectorXd e = Eigen::VectorXd::Zero(d.size() > 1 ? d.size() - 1 : 0);
  for (int i = 0; i < e.size(); ++i) e[i] = beta[i];
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig;
  eig.computeFromTridiagonal(d, e, Eigen::EigenvaluesOnly);
  return {eig.eigenvalues().minCoeff(), eig.eigenvalues().maxCoeff()};
}

// The interior's springs (skeleton and ties): far stiffer than the surface's, they make a
// plain Jacobi sweep crawl, so the preconditioner takes them whole.
bool interior_spring(const Spring& s) {
  return is_interior(s.family);
}

// P = S's diagonal plus the interior springs' off-diagonal entries, over the points `row`
// maps to rows (-1: left out). P = S_interior + diag(everything else): positive definite, and
// sparse to factor (the spokes hang surface points on a tree of atoms: little fill).
Eigen::SparseMatrix<double> interior_preconditioner(const SpringModel& model, double dt,
                                                    const std::vector<double>& diag,
                                                    const std::vector<int>& row, int rows) {
  std::vector<Eigen::Triplet<double>> t;
  for (size_t i = 0; i < row.size(); ++i)
    if (row[i] >= 0) t.emplace_back(row[i], row[i], diag[i]);
  for (const Spring& sp : model.springs) {
    if (!interior_spring(sp)) continue;
    const double k = sp.stiffness + sp.damping / dt;
    for (int a = 0; a < sp.count; ++a)
      for (int b = 0; b < sp.count; ++b) {
        const int ra = row[sp.points[a]], rb = row[sp.points[b]];
        if (a != b && ra >= 0 && rb >= 0) t.emplace_back(ra, rb, k * sp.weights[a] * sp.weights[b]);
      }
  }
  Eigen::SparseMatrix<double> P(rows, rows);
  P.setFromTriplets(t.begin(), t.end());
  return P;
}

// a x b lane by lane: with t = a b_yzx - a_yzx b = (z, x, y) of the product, a x b = t_yzx.
// The fourth lanes stay zero where a's and b's are.
__attribute__((always_inline)) inline Lane4 cross4(Lane4 a, Lane4 b) {
  const Lane4 t = a * shuffle4<1, 2, 0, 3>(b, b) - shuffle4<1, 2, 0, 3>(a, a) * b;
  return shuffle4<1, 2, 0, 3>(t, t);
}

// The enclosed volume V at x4 (4 per point) and dV/dx into u4 (4 per point, zeroed here), the
// model's add_volume_gradient in vector lanes: each step's volume term takes it, at a third of
// the time. Face corners relative to `origin4`, as there.
MEDSPRING_SIMD_CLONES double volume_gradient4(const Face* faces, int count, const double* x4,
                                              const double* origin4, int points, double* u4) {
  std::fill(u4, u4 + 4 * static_cast<size_t>(points), 0.0);
  const Lane4 o = load4(origin4);
  Lane4 six_v = {0, 0, 0, 0};
  for (int f = 0; f < count; ++f) {
    const size_t i = 4 * static_cast<size_t>(faces[f][0]), j = 4 * static_cast<size_t>(faces[f][1]),
                 k = 4 * static_cast<size_t>(faces[f][2]);
    const Lane4 a = load4(x4 + i) - o, b = load4(x4 + j) - o, c = load4(x4 + k) - o;
    const Lane4 bc = cross4(b, c);
    six_v += a * bc;
    store4(u4 + i, load4(u4 + i) + bc);
    store4(u4 + j, load4(u4 + j) + cross4(c, a));
    store4(u4 + k, load4(u4 + k) + cross4(a, b));
  }
  for (int i = 0; i < points; ++i)
    store4(u4 + 4 * static_cast<size_t>(i), (1.0 / 6) * load4(u4 + 4 * static_cast<size_t>(i)));
  return (six_v[0] + six_v[1] + six_v[2]) / 6;
}

// One Chebyshev-extrapolated Jacobi sweep over free rows [begin, end) (`rows` maps them to
// points, or null where every point is free), each point's spring part gathered from the
// springs' terms g4 as it goes:
//   next = omega (z + (g / D) (base + sum w g_s - linear z) - prev) + prev,
// coef holding g / D and linear per point. Returns the largest squared move. The fourth lanes
// stay zero.
MEDSPRING_SIMD_CLONES double chebyshev_rows(const int* rows, int begin, int end,
                                            IncidenceView incidence, const double* g4,
                                            const double* base4, const double* z4,
                                            const double* prev4, const double* coef, double omega,
                                            double* next4) {
  double change = 0;
  for (int r = begin; r < end; ++r) {
    const int i = rows ? rows[r] : r;
    const size_t k = 4 * static_cast<size_t>(i);
    const Lane4 z = load4(z4 + k), prev = load4(prev4 + k);
    const Lane4 springs = gather_row4(incidence, g4, i);
    const Lane4 jacobi = z + coef[2 * i] * (load4(base4 + k) + springs - coef[2 * i + 1] * z);
    const Lane4 next = omega * (jacobi - prev) + prev;
    store4(next4 + k, next);
    const Lane4 moved = (next - z) * (next - z);
    change = std::max(change, moved[0] + moved[1] + moved[2]);
  }
  return change;
}

// The preconditioned sweep's work, fused into the passes of P's factor (rows in its order, 4
// doubles a row; `point` maps them to points), each kernel one pass of Cholesky3::forward() or
// backward():
// - residual_forward: L y = r, r = base + springs - linear z (+ f u, the volume term's force,
//   where u is given) made for each row as the pass reaches it;
// - low_rank_forward: L v = V s, the low-rank part's right-hand side;
// - update_backward: L^T v = v, and as each row's v is final, with y = P^-1 r (where given;
//   else v is y itself),
//     next = omega (z + relaxation (y + v) - prev) + prev,
//   returning the largest squared move.
// One pass each instead of a pass for each of these and a copy into and out of the factor's
// order around each solve: a kidney hybrid's rows are few (about 500), so passes, not
// arithmetic, are the time.
MEDSPRING_SIMD_CLONES double residual_forward(const int* order, int count, int step, TriangleView L,
                                              const int* point, IncidenceView incidence,
                                              const double* g4, const double* base4,
                                              const double* z4, const double* coef,
                                              const double* u4, double f, double* y4) {
  fused_triangular_pass(
      order, count, step, L, y4,
      [&](int p) {
        const int i = point[p];
        const size_t k = 4 * static_cast<size_t>(i);
        Lane4 res =
            load4(base4 + k) + gather_row4(incidence, g4, i) - coef[2 * i + 1] * load4(z4 + k);
        if (u4) res += f * load4(u4 + 4 * static_cast<size_t>(p));
        return res;
      },
      [](int, Lane4) {});
  return 0;
}

MEDSPRING_SIMD_CLONES double low_rank_forward(const int* order, int count, int step, TriangleView L,
                                              const LowRankCorrection::Rows& low_rank, double* v4) {
  fused_triangular_pass(
      order, count, step, L, v4, [&](int p) { return LowRankCorrection::row_term(low_rank, p); },
      [](int, Lane4) {});
  return 0;
}

MEDSPRING_SIMD_CLONES double update_backward(const int* order, int count, int step, TriangleView Lt,
                                             const int* point, const double* solved4,
                                             const double* z4, const double* prev4,
                                             double relaxation, double omega, double* v4,
                                             double* next4) {
  double change = 0;
  fused_triangular_pass(
      order, count, step, Lt, v4, [&](int p) { return load4(v4 + 4 * static_cast<size_t>(p)); },
      [&](int p, Lane4 v) {
        const size_t k = 4 * static_cast<size_t>(point[p]);
        const Lane4 y = solved4 ? load4(solved4 + 4 * static_cast<size_t>(p)) + v : v;
        const Lane4 z = load4(z4 + k), prev = load4(prev4 + k);
        const Lane4 next = omega * (z + relaxation * y - prev) + prev;
        store4(next4 + k, next);
        const Lane4 moved = (next - z) * (next - z);
        change = std::max(change, moved[0] + moved[1] + moved[2]);
      });
  return change;
}

// u . (z - x) over the rows (u in the factor's order, z and x by point), in two sums.
MEDSPRING_SIMD_CLONES double volume_moved(int rows, const int* point, const double* u4,
                                          const double* z4, const double* x4) {
  Lane4 sum[2] = {{0, 0, 0, 0}, {0, 0, 0, 0}};
  for (int p = 0; p < rows; ++p) {
    const size_t k = 4 * static_cast<size_t>(point[p]);
    sum[p & 1] += load4(u4 + 4 * static_cast<size_t>(p)) * (load4(z4 + k) - load4(x4 + k));
  }
  const Lane4 total = sum[0] + sum[1];
  return total[0] + total[1] + total[2];
}

}  // namespace

ProjectiveSolver::ProjectiveSolver(const SpringModel& model, const SolverOptions& options)
    : m_model(model),
      m_options(options),
      m_threads(std::max(1, options.threads)),
      m_projected(model, true) {
  m_projected.set_threads(m_threads);
  // K = sum k A^T A over every spring, and the anchors sum k A^T b (b the springs' offsets):
  // the parts of each step's right-hand side that depend on the model only.
  const int n = model.num_points();
  std::vector<Eigen::Triplet<double>> k;
  m_anchor.assign(3 * static_cast<size_t>(n), 0.0);
  for (const Spring& sp : model.springs) {
    for (int a = 0; a < sp.count; ++a)
      for (int b = 0; b < sp.count; ++b)
        k.emplace_back(sp.points[a], sp.points[b], sp.stiffness * sp.weights[a] * sp.weights[b]);
    for (int a = 0; a < sp.count; ++a)
      for (int c = 0; c < 3; ++c)
        m_anchor[3 * sp.points[a] + c] += sp.weights[a] * sp.stiffness * sp.offset[c];
  }
  Eigen::SparseMatrix<double, Eigen::RowMajor> K(n, n);
  K.setFromTriplets(k.begin(), k.end());
  m_stiffness_start.assign(K.outerIndexPtr(), K.outerIndexPtr() + n + 1);
  m_stiffness_col.assign(K.innerIndexPtr(), K.innerIndexPtr() + K.nonZeros());
  m_stiffness_value.assign(K.valuePtr(), K.valuePtr() + K.nonZeros());
  Vec3 lo, hi;
  rest_bounds(model, lo, hi);
  m_motion_floor = std::max(1e-12, kMotionFloor * (hi - lo).norm());
  m_interior = std::any_of(model.springs.begin(), model.springs.end(), interior_spring);
  m_preconditioned = m_interior || model.volume_modulus > 0;
  m_return_stiffness.assign(n, 0.0);
  m_return_damping.assign(n, 0.0);
  m_return_anchor.assign(3 * static_cast<size_t>(n), 0.0);
  for (const Spring& sp : model.springs) {
    if (!folded_anchor(sp, model.damper_mode)) continue;  // as SpringKernels leaves out
    const int i = sp.points[0];
    const double w = sp.weights[0];
    m_return_stiffness[i] += sp.stiffness * w * w;
    m_return_damping[i] += sp.damping * w * w;
    for (int c = 0; c < 3; ++c) m_return_anchor[3 * i + c] += sp.stiffness * w * sp.offset[c];
  }
  m_stiffness_row_sum.assign(n, 0.0);
  for (int i = 0; i < n; ++i)
    for (int e = m_stiffness_start[i]; e < m_stiffness_start[i + 1]; ++e)
      m_stiffness_row_sum[i] += m_stiffness_value[e];
  if (model.damper_mode == DamperMode::AlongSpring) {  // AlongSpringEverywhere keeps them
    bool any = std::any_of(model.springs.begin(), model.springs.end(),
                           [](const Spring& s) { return s.damping > 0; });
    if (any)
      logger().debug(
          "projective solver: spring dampers act on the whole relative velocity (isotropic)");
  }
}

namespace {
// The diagonal of the global matrix S = M/dt^2 + C/dt + sum (k + c/dt) A^T A (the same for x, y
// and z), for the spectrum and the Jacobi sweep.
std::vector<double> global_diagonal(const SpringModel& model, double dt) {
  const int n = model.num_points();
  std::vector<double> diag(n);
  for (int i = 0; i < n; ++i) diag[i] = model.mass[i] / (dt * dt) + model.point_damping[i] / dt;
  for (const Spring& sp : model.springs)
    for (int a = 0; a < sp.count; ++a)
      diag[sp.points[a]] += (sp.stiffness + sp.damping / dt) * sp.weights[a] * sp.weights[a];
  return diag;
}

// sweep_spectrum with P the interior's preconditioner over every point, less the clusters'
// turns and with the volume term's rank-one part, as the sweep uses it.
std::pair<double, double> preconditioned_spectrum(const SpringModel& model, double dt,
                                                  const std::vector<double>& diag) {
  const int n = model.num_points();
  std::vector<int> all(n);
  for (int i = 0; i < n; ++i) all[i] = i;
  const Eigen::SparseMatrix<double> P = interior_preconditioner(model, dt, diag, all, n);
  Cholesky3 factor;
  if (!factor.factor(P))
    throw InputError(
        "projective solver",
        "the interior's preconditioner is not positive definite (are all masses positive?)");
  using Rows3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
  // P as the sweep uses it: less the clusters' turns, with the volume term's rank-one part.
  Eigen::VectorXd u;
  const double coef = volume_rank_one(model, model.rest_positions, u);
  LowRankCorrection low_rank;
  low_rank.build(model, all, n, P, factor.order(), interior_spring,
                 std::vector<double>(u.data(), u.data() + u.size()), coef);
  return sweep_spectrum(
      model, dt,
      [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
        const Rows3 pv = P * Eigen::Map<const Rows3>(v.data(), n, 3);
        Eigen::VectorXd out =
            Eigen::Map<const Eigen::VectorXd>(pv.data(), 3 * static_cast<Eigen::Index>(n));
        low_rank.add_product(v.data(), out.data());
        return out;
      },
      [&](Eigen::VectorXd& v) {
        low_rank.solve(v.data(), [&](double* y4) { factor.solve_in_order(y4); });
      });
}

// sweep_spectrum with P S's diagonal.
std::pair<double, double> diagonal_spectrum(const SpringModel& model, double dt,
                                            const std::vector<double>& diag) {
  return sweep_spectrum(
      model, dt,
      [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
        Eigen::VectorXd out(v.size());
        for (Eigen::Index i = 0; i < v.size(); ++i) out[i] = diag[i / 3] * v[i];
        return out;
      },
      [&](Eigen::VectorXd& v) {
        for (Eigen::Index i = 0; i < v.size(); ++i) v[i] /= diag[i / 3];
      });
}
}  // namespace

bool ProjectiveSolver::prepare(double dt, const std::vector<int>& fixed) {
  if (dt == m_dt && fixed == m_fixed) return false;
  m_dt = dt;
  m_fixed = fixed;
  index_points(fixed);
  const std::vector<double> diag = global_diagonal(m_model, dt);
  // The spectrum of the whole model's iteration, so a grasp does not recompute it.
  if (m_options.global_step != GlobalStep::Direct && dt != m_spectrum_dt)
    estimate_sweep_spectrum(dt, diag);
  choose_global_step(dt);
  if (m_global == GlobalStep::Chebyshev)
    prepare_sweep(dt, diag);
  else
    prepare_direct(dt);
  return true;
}

void ProjectiveSolver::index_points(const std::vector<int>& fixed) {
  const int n = m_model.num_points();
  m_free_index.assign(n, -1);
  m_fixed_index.assign(n, -1);
  m_free.clear();
  int nf = 0, nc = 0;
  size_t c = 0;
  for (int i = 0; i < n; ++i) {
    if (c < fixed.size() && fixed[c] == i) {
      m_fixed_index[i] = nc++;
      ++c;
    } else {
      m_free_index[i] = nf++;
      m_free.push_back(i);
    }
  }
}

void ProjectiveSolver::estimate_sweep_spectrum(double dt, const std::vector<double>& diag) {
  double lo = 0, hi = 0;
  std::tie(lo, hi) = m_preconditioned ? preconditioned_spectrum(m_model, dt, diag)
                                      : diagonal_spectrum(m_model, dt, diag);
  // Lanczos's extreme values lie just inside the true ones; widen them so the Chebyshev
  // interval covers the spectrum (an interval too wide only slows convergence a little).
  lo = std::max(lo * 0.9, 1e-9 * hi);
  hi *= 1.05;
  m_relaxation = 2.0 / (lo + hi);
  m_rho = (hi - lo) / (hi + lo);
  m_spectrum_dt = dt;
  logger().debug(
      "projective solver: the sweep's P^-1 H in [{:.4g}, {:.4g}] (P {}{}), relaxation {:.4g}, "
      "rho {:.6f}",
      lo, hi, m_interior ? "S's diagonal and the interior" : "S's diagonal",
      m_model.volume_modulus > 0 ? " and the volume term" : "", m_relaxation, m_rho);
}

void ProjectiveSolver::choose_global_step(double dt) {
  const bool sweep_wanted = m_options.global_step != GlobalStep::Direct;
  m_global = m_options.global_step == GlobalStep::Auto
                 ? (sweep_wanted && m_rho <= kAutoRho ? GlobalStep::Chebyshev : GlobalStep::Direct)
                 : m_options.global_step;
  if (m_options.global_step == GlobalStep::Chebyshev && m_rho > kAutoRho && dt == m_spectrum_dt &&
      m_warned_dt != dt) {
    m_warned_dt = dt;
    logger().warn(
        "projective solver: the Chebyshev global step contracts slowly on this model at dt = {} s "
        "(rho = {:.4f} > {}): expect unconverged, possibly unstable steps; 'auto' or 'direct' use "
        "the factor",
        dt, m_rho, kAutoRho);
  }
}

void ProjectiveSolver::prepare_sweep(double dt, const std::vector<double>& diag) {
  const int n = m_model.num_points();
  const int nf = static_cast<int>(m_free.size());
  // Matrix-free: per point the relaxation over S's diagonal and the residual's linear part
  // (mass, point dampers, return springs).
  m_sweep_coef.resize(2 * static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    m_sweep_coef[2 * i] = m_relaxation / diag[i];
    m_sweep_coef[2 * i + 1] = m_model.mass[i] / (dt * dt) +
                              (m_model.point_damping[i] + m_return_damping[i]) / dt +
                              m_return_stiffness[i];
  }
  if (m_preconditioned) {
    const Eigen::SparseMatrix<double> P =
        interior_preconditioner(m_model, dt, diag, m_free_index, nf);
    if (!m_preconditioner.factor(P, m_threads, true))
      throw InputError(
          "projective solver",
          "the interior's preconditioner is not positive definite (are all masses positive?)");
    // The volume term's rank-one part joins P with its u at rest: built once, it stays a close
    // preconditioner as the organ deforms (the residual takes each step's own u), and depends
    // on no step's state (a restored run steps on bit for bit).
    Eigen::VectorXd u;
    const double coef = volume_rank_one(m_model, m_model.rest_positions, u);
    std::vector<double> u_free(3 * static_cast<size_t>(nf));
    for (int r = 0; r < nf; ++r)
      for (int c = 0; c < 3; ++c) u_free[3 * r + c] = u[3 * m_free[r] + c];
    m_low_rank.build(m_model, m_free_index, nf, P, m_preconditioner.order(), interior_spring,
                     u_free, coef);
    m_factor_point.assign(nf, 0);
    for (int r = 0; r < nf; ++r) m_factor_point[m_preconditioner.order()[r]] = m_free[r];
    m_solved4.assign(4 * static_cast<size_t>(nf), 0.0);
    m_low_rank4.assign(4 * static_cast<size_t>(nf), 0.0);
  }
  logger().debug("projective solver: {} free points, Chebyshev global step{}", nf,
                 m_preconditioned ? fmt::format(" preconditioned ({} nonzeros in P's factor)",
                                                m_preconditioner.nonzeros())
                                  : "");
  for (auto* v : {&m_x4, &m_base4, &m_z4, &m_z4_prev, &m_z4_next})
    v->assign(4 * static_cast<size_t>(n), 0.0);
}

// The direct global step: S's free block, factored, and its coupling to the fixed points.
void ProjectiveSolver::prepare_direct(double dt) {
  const int n = m_model.num_points();
  const int nf = static_cast<int>(m_free.size());
  const int nc = n - nf;
  std::vector<Eigen::Triplet<double>> ff, fc;
  auto add = [&](int i, int j, double v) {
    if (m_free_index[i] < 0) return;
    if (m_free_index[j] >= 0)
      ff.emplace_back(m_free_index[i], m_free_index[j], v);
    else
      fc.emplace_back(m_free_index[i], m_fixed_index[j], v);
  };
  for (int i = 0; i < n; ++i)
    add(i, i, m_model.mass[i] / (dt * dt) + m_model.point_damping[i] / dt);
  for (const Spring& s : m_model.springs) {
    const double k = s.stiffness + s.damping / dt;
    if (k == 0) continue;
    for (int a = 0; a < s.count; ++a)
      for (int b = 0; b < s.count; ++b)
        add(s.points[a], s.points[b], k * s.weights[a] * s.weights[b]);
  }
  m_matrix.resize(nf, nf);
  m_matrix.setFromTriplets(ff.begin(), ff.end());
  m_coupling.resize(nf, nc);
  m_coupling.setFromTriplets(fc.begin(), fc.end());
  if (!m_factor.factor(m_matrix, m_threads))
    throw InputError("projective solver",
                     "the global matrix is not positive definite (are all masses positive?)");
  logger().debug("projective solver: {} free points, {} nonzeros in the matrix, {} in its factor",
                 nf, m_matrix.nonZeros(), m_factor.nonzeros());
  m_rhs.assign(3 * static_cast<size_t>(nf), 0.0);
  m_base.assign(3 * static_cast<size_t>(nf), 0.0);
  m_full.assign(3 * static_cast<size_t>(n), 0.0);
  m_fixed_pos.resize(nc, 3);
  m_start_pos.resize(nf, 3);
  m_x4.assign(4 * static_cast<size_t>(n), 0.0);
}

VolumeStep ProjectiveSolver::begin_volume_step(const StepLoads& loads) {
  VolumeStep v;
  if (!(m_model.volume_modulus > 0) || m_model.surface_faces.empty()) return v;
  v.coef = m_model.volume_modulus / m_model.rest_volume;
  const int n = m_model.num_points();
  const double origin4[4] = {m_model.rest_positions[0], m_model.rest_positions[1],
                             m_model.rest_positions[2], 0.0};
  m_volume_u4.resize(4 * static_cast<size_t>(n));
  const double volume =
      volume_gradient4(m_model.surface_faces.data(), static_cast<int>(m_model.surface_faces.size()),
                       m_x4.data(), origin4, n, m_volume_u4.data());
  v.excess = volume - m_model.rest_volume;
  for (size_t c = 0; c < loads.fixed.size(); ++c) {
    const size_t i = static_cast<size_t>(loads.fixed[c]);
    for (int a = 0; a < 3; ++a)
      v.excess += m_volume_u4[4 * i + a] * (loads.targets[c][a] - m_x4[4 * i + a]);
  }
  const int nf = static_cast<int>(m_free.size());
  if (m_global == GlobalStep::Chebyshev) {
    m_volume_u4f.resize(4 * static_cast<size_t>(nf));
    for (int p = 0; p < nf; ++p)
      for (int c = 0; c < 3; ++c)
        m_volume_u4f[4 * p + c] = m_volume_u4[4 * static_cast<size_t>(m_factor_point[p]) + c];
  } else {
    m_volume_uf.resize(3 * static_cast<size_t>(nf));
    for (int r = 0; r < nf; ++r)
      for (int c = 0; c < 3; ++c)
        m_volume_uf[3 * r + c] = m_volume_u4[4 * static_cast<size_t>(m_free[r]) + c];
  }
  return v;
}

// The parts of the direct step's right-hand side that stay the same over its iterations, into
// m_base (free rows), with the fixed points' targets and the free points' start.
void ProjectiveSolver::begin_direct_step(const SimState& s, const StepLoads& loads, double dt) {
  const int n = m_model.num_points();
  const int nf = static_cast<int>(m_free.size());
  const bool has_force = loads.force.size() == 3 * n;
  for (size_t c = 0; c < loads.fixed.size(); ++c)
    m_fixed_pos.row(m_fixed_index[loads.fixed[c]]) = loads.targets[c].transpose();

  // The part of the right-hand side that does not change between iterations. With G the
  // global matrix (M/dt^2 + C/dt + sum (k + c/dt) A^T A) and K = sum k A^T A, backward Euler's
  // G z = M (x + dt v)/dt^2 + C x/dt + sum c/dt A^T A x + f - sum k A^T b + k A^T p equals
  // G (z - x) = M v/dt + f - K x - anchors + k A^T p, and for the free rows u = z - x0 the fixed
  // points' part moves right: - G_fc (targets - their positions now).
  for (int i = 0; i < n; ++i) {
    const double* xi = s.x.data() + 3 * i;
    double kx[3] = {0, 0, 0};
    for (int e = m_stiffness_start[i]; e < m_stiffness_start[i + 1]; ++e) {
      const double* xj = s.x.data() + 3 * m_stiffness_col[e];
      // Differences: a spring's weights sum to zero, so the large terms in x cancel exactly.
      for (int c = 0; c < 3; ++c) kx[c] += m_stiffness_value[e] * (xj[c] - xi[c]);
    }
    const double row_sum = m_stiffness_row_sum[i];  // the zero-length springs' k
    for (int c = 0; c < 3; ++c)
      m_full[3 * i + c] = m_model.mass[i] * s.v[3 * i + c] / dt - kx[c] - row_sum * xi[c] -
                          m_anchor[3 * i + c] + (has_force ? loads.force[3 * i + c] : 0.0);
  }
  for (int r = 0; r < nf; ++r)
    for (int c = 0; c < 3; ++c) m_base[3 * r + c] = m_full[3 * m_free[r] + c];
  for (int r = 0; r < nf; ++r) m_start_pos.row(r) = s.x.segment<3>(3 * m_free[r]).transpose();
  if (m_fixed_pos.rows() > 0) {
    Eigen::MatrixX3d moved = m_fixed_pos;
    for (size_t c = 0; c < loads.fixed.size(); ++c)
      moved.row(m_fixed_index[loads.fixed[c]]) -= s.x.segment<3>(3 * loads.fixed[c]).transpose();
    const Eigen::MatrixX3d coupled = m_coupling * moved;
    for (int r = 0; r < nf; ++r)
      for (int c = 0; c < 3; ++c) m_base[3 * r + c] -= coupled(r, c);
  }
  // The volume term, linear over the step: its constant part (with the fixed points' moves)
  // joins the base; its rank-one part the factor, by Sherman-Morrison.
  if (m_model.volume_modulus > 0 || m_projected.along_spring_dampers())  // the step's start
    for (int i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) m_x4[4 * i + c] = s.x[3 * i + c];
  const VolumeStep vol = begin_volume_step(loads);
  if (vol.coef > 0)
    for (size_t k = 0; k < m_volume_uf.size(); ++k)
      m_base[k] -= vol.coef * vol.excess * m_volume_uf[k];
  m_direct_volume.set(m_volume_uf, vol.coef, [&](double* y) { m_factor.solve(y); });
}

StepInfo ProjectiveSolver::step(SimState& s, const StepLoads& loads, double dt) {
  // Steps are timed only while the thread trial runs: the clock stays off the hot path after.
  const bool timed = m_options.threads == 0 && !(m_trial && m_trial->decided());
  const auto t0 =
      timed ? std::chrono::steady_clock::now() : std::chrono::steady_clock::time_point{};
  StepInfo info;
  if (prepare(dt, loads.fixed)) info.factorizations = 1;
  if (m_options.threads == 0 && !m_trial) begin_thread_trial();
  if (m_trial && m_trial->threads() != m_threads) use_threads(m_trial->threads());
  const StepInfo done =
      m_global == GlobalStep::Chebyshev ? chebyshev_step(s, loads, dt) : direct_step(s, loads, dt);
  info.iterations = done.iterations;
  if (timed) {
    m_trial->record(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    if (m_trial->decided())
      logger().debug(
          "projective solver: {} thread(s) (median step {:.4g} s on one, {:.4g} s on {})",
          m_trial->threads(), m_trial->median_one(), m_trial->median_candidate(),
          std::max(1u, std::thread::hardware_concurrency()));
  }
  return info;
}

void ProjectiveSolver::begin_thread_trial() {
  // Threads split the residual's loops only from kParallelResidualPoints points, and the
  // factors' solves only where they are large: below both, one thread is the only choice.
  const bool splits =
      m_model.num_points() >= kParallelResidualPoints ||
      (m_global == GlobalStep::Direct ? m_factor.splits()
                                      : m_preconditioned && m_preconditioner.splits());
  m_trial.emplace(splits ? static_cast<int>(std::thread::hardware_concurrency()) : 1);
}

void ProjectiveSolver::use_threads(int threads) {
  m_threads = threads;
  m_projected.set_threads(threads);
  m_factor.set_threads(threads);
  m_preconditioner.set_threads(threads);
}

StepInfo ProjectiveSolver::direct_step(SimState& s, const StepLoads& loads, double dt) {
  StepInfo info;
  const int nf = static_cast<int>(m_free.size());
  begin_direct_step(s, loads, dt);

  // First guess: the motion carried on (SimState::acceleration), prescribed points at their
  // targets.
  Eigen::VectorXd z = s.x + dt * s.v;
  const double speed = s.v.norm();
  // Dampers along their springs leave modes undamped that this matrix resolves slowly (a
  // length-only tie's swing, which its (k + c/dt) A^T A resists as if it were a stretch); an
  // acceleration carried on into them builds on itself (the kidney's paper hybrid under the
  // probe went from 0.998 of its volume to -0.42), so those steps start from x + dt v.
  const Carry carry =
      m_projected.along_spring_dampers() ? Carry::None : carry_on(s, dt, speed, false);
  if (carry != Carry::None)
    for (Eigen::Index k = 0; k < z.size(); ++k) z[k] += (dt * dt) * carried(s, carry, k);
  for (size_t c = 0; c < loads.fixed.size(); ++c)
    z.segment<3>(3 * loads.fixed[c]) = loads.targets[c];
  const double scale = std::max(m_motion_floor, dt * speed);
  const bool warm = m_projected.start_rotations_from(s.cluster_rotations);
  m_projected.begin_along_spring_dampers(m_x4.data(), 1.0 / dt);
  for (int it = 0; it < m_options.iterations; ++it) {
    // Local step: each spring's d projected onto the sphere of its rest length.
    std::fill(m_full.begin(), m_full.end(), 0.0);
    m_projected.add_projections(z.data(), m_full.data(), it > 0 || warm);
    for (int r = 0; r < nf; ++r)
      for (int c = 0; c < 3; ++c) m_rhs[3 * r + c] = m_base[3 * r + c] + m_full[3 * m_free[r] + c];
    // Global step: one solve with the prefactored matrix, x, y and z together.
    m_factor.solve(m_rhs.data());
    m_direct_volume.apply(m_rhs.data());
    double change = 0;
    for (int r = 0; r < nf; ++r) {
      double* zi = z.data() + 3 * m_free[r];
      const double nx = m_start_pos(r, 0) + m_rhs[3 * r], ny = m_start_pos(r, 1) + m_rhs[3 * r + 1],
                   nz = m_start_pos(r, 2) + m_rhs[3 * r + 2];
      const double dx = nx - zi[0], dy = ny - zi[1], dz = nz - zi[2];
      change = std::max(change, dx * dx + dy * dy + dz * dz);
      zi[0] = nx;
      zi[1] = ny;
      zi[2] = nz;
    }
    ++info.iterations;
    if (m_options.tolerance > 0 && std::sqrt(change) < m_options.tolerance * scale) break;
  }
  if (m_model.clusters > 0) m_projected.save_rotations(s.cluster_rotations);
  std::swap(s.earlier_acceleration, s.acceleration);
  s.acceleration = ((z - s.x) / dt - s.v) / dt;
  s.v = (z - s.x) / dt;
  s.x = z;
  s.time += dt;
  return info;
}

namespace {
// The step's end z (4 per point) into the state: positions, velocities and accelerations.
void end_step4(SimState& s, const double* z4, int n, double dt) {
  std::swap(s.earlier_acceleration, s.acceleration);
  s.acceleration.resize(3 * n);
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      const double z = z4[4 * i + c], v = (z - s.x[3 * i + c]) / dt;
      s.acceleration[3 * i + c] = (v - s.v[3 * i + c]) / dt;
      s.v[3 * i + c] = v;
      s.x[3 * i + c] = z;
    }
}
}  // namespace

// The step's start and first guess (4 per point), the residual's constant part, and the volume
// term's linear force over the step.
VolumeStep ProjectiveSolver::begin_chebyshev_step(const SimState& s, const StepLoads& loads,
                                                  double dt, double speed) {
  const int n = m_model.num_points();
  const bool has_force = loads.force.size() == 3 * n;
  // With z the positions at the step's end, backward Euler's residual is
  //   r(z) = M v/dt + f - (M/dt^2 + C/dt)(z - x) + sum A^T (k p - (k + c/dt) d(z) + (c/dt) d(x)),
  // p each spring's local step; the springs' terms come from SpringKernels::spring_terms, the
  // return springs' (linear, one point) are folded into the per-point part here, and the
  // dampers' constant part sum A^T (c/dt) d(x) by begin_residual_step:
  //   r = base + springs - linear z,
  //   base = M v/dt + f - sum k w (w x + b) + sum A^T (c/dt) d(x) + linear x,
  //   linear = M/dt^2 + C/dt + sum (k + c/dt) w^2 (the return springs' sums).
  // One sweep is z += relaxation P^-1 r(z), P S's diagonal (or that plus the interior's
  // springs, less its clusters' turns): the Jacobi sweep on S u = rhs, without forming S.
  const Carry carry = carry_on(s, dt, speed, true);
  for (int i = 0; i < n; ++i) {
    const double* xi = s.x.data() + 3 * i;
    for (int c = 0; c < 3; ++c) {
      m_x4[4 * i + c] = xi[c];
      m_z4[4 * i + c] = xi[c] + dt * (s.v[3 * i + c] + dt * carried(s, carry, 3 * i + c));
      m_base4[4 * i + c] = m_model.mass[i] * s.v[3 * i + c] / dt +
                           (has_force ? loads.force[3 * i + c] : 0.0) -
                           m_return_stiffness[i] * xi[c] - m_return_anchor[3 * i + c] +
                           m_sweep_coef[2 * i + 1] * xi[c];
    }
  }
  for (size_t c = 0; c < loads.fixed.size(); ++c)
    for (int a = 0; a < 3; ++a) m_z4[4 * loads.fixed[c] + a] = loads.targets[c][a];
  m_projected.begin_residual_step(m_x4.data(), 1.0 / dt, m_base4.data());
  // The volume term's force at z, linear over the step, into the residual.
  const VolumeStep vol = begin_volume_step(loads);
  // The fixed points sit at their targets in all three iterates; the sweep moves free ones only.
  m_z4_prev = m_z4;
  m_z4_next = m_z4;
  return vol;
}

// One sweep z += relaxation A^-1 r(z), A = P and its low-rank part, with Chebyshev's
// extrapolation omega, into m_z4_next; `first`: the step's first iteration. Returns the largest
// squared move.
double ProjectiveSolver::preconditioned_sweep(const VolumeStep& vol, bool first, double omega) {
  const int nf = static_cast<int>(m_free.size());
  const bool volume = vol.coef > 0;
  const double f =
      volume
          ? -vol.coef * (vol.excess + volume_moved(nf, m_factor_point.data(), m_volume_u4f.data(),
                                                   m_z4.data(), m_x4.data()))
          : 0.0;
  m_preconditioner.forward([&](const int* order, int count, int step, TriangleView t) {
    return residual_forward(order, count, step, t, m_factor_point.data(), m_projected.incidence(),
                            m_projected.terms4(), m_base4.data(), m_z4.data(), m_sweep_coef.data(),
                            volume ? m_volume_u4f.data() : nullptr, f, m_solved4.data());
  });
  const auto update = [&](const double* solved4, double* v4) {
    return m_preconditioner.backward([&](const int* order, int count, int step, TriangleView t) {
      return update_backward(order, count, step, t, m_factor_point.data(), solved4, m_z4.data(),
                             m_z4_prev.data(), m_relaxation, omega, v4, m_z4_next.data());
    });
  };
  if (m_low_rank.empty()) return update(nullptr, m_solved4.data());
  m_preconditioner.backward([&](const int* order, int count, int step, TriangleView t) {
    return triangular_pass(order, count, step, t, m_solved4.data());
  });
  // The clusters' rotations as of the step's first iteration: one preconditioner per step.
  if (first) m_low_rank.set_rotations(m_projected.rotations());
  m_low_rank.set_coefficients(m_solved4.data());
  const LowRankCorrection::Rows low_rank = m_low_rank.rows();
  m_preconditioner.forward([&](const int* order, int count, int step, TriangleView t) {
    return low_rank_forward(order, count, step, t, low_rank, m_low_rank4.data());
  });
  return update(m_solved4.data(), m_low_rank4.data());
}

StepInfo ProjectiveSolver::chebyshev_step(SimState& s, const StepLoads& loads, double dt) {
  StepInfo info;
  const int n = m_model.num_points();
  const int nf = static_cast<int>(m_free.size());
  const double speed = s.v.norm();
  const VolumeStep vol = begin_chebyshev_step(s, loads, dt, speed);
  const double scale = std::max(m_motion_floor, dt * speed);
  const double rho2 = m_rho * m_rho;
  double omega = 1, last_change = 0;
  int chebyshev = 0;  // iterations since the recurrence (re)started
  const bool warm = m_projected.start_rotations_from(s.cluster_rotations);
  for (int it = 0; it < m_options.iterations; ++it) {
    m_projected.spring_terms(m_z4.data(), it > 0 || warm);
    // Chebyshev's extrapolation of the sweep (plain the first time).
    omega = chebyshev == 0 ? 1.0 : chebyshev == 1 ? 2.0 / (2.0 - rho2) : 4.0 / (4.0 - rho2 * omega);
    ++chebyshev;
    const int* rows = nf == n ? nullptr : m_free.data();
    const auto sweep = [&](int begin, int end) {
      return chebyshev_rows(rows, begin, end, m_projected.incidence(), m_projected.terms4(),
                            m_base4.data(), m_z4.data(), m_z4_prev.data(), m_sweep_coef.data(),
                            omega, m_z4_next.data());
    };
    double change = 0;
    if (m_preconditioned) {
      change = preconditioned_sweep(vol, it == 0, omega);
    } else if (m_threads > 1 && nf >= kParallelResidualPoints) {
      const int threads = m_threads;
#pragma omp parallel for schedule(static, 1) num_threads(threads) reduction(max : change)
      for (int t = 0; t < threads; ++t)
        change =
            std::max(change, sweep(static_cast<int>(static_cast<long>(nf) * t / threads),
                                   static_cast<int>(static_cast<long>(nf) * (t + 1) / threads)));
    } else {
      change = sweep(0, nf);
    }
    std::swap(m_z4_prev, m_z4);
    std::swap(m_z4, m_z4_next);
    ++info.iterations;
    if (m_options.tolerance > 0 && std::sqrt(change) < m_options.tolerance * scale) break;
    // The recurrence assumes the linear part's spectrum; where the springs' nonlinearity (a
    // compressed spring pushes outward) makes updates grow instead, start it afresh.
    if (it >= 2 && change > 4 * last_change) chebyshev = 0;
    last_change = change;
  }
  if (m_model.clusters > 0) m_projected.save_rotations(s.cluster_rotations);
  end_step4(s, m_z4.data(), n, dt);
  s.time += dt;
  return info;
}

}  // namespace medspring
