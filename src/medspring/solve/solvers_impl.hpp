#pragma once
// The three solvers' classes (internal to the solve module; use make_solver()).

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <optional>

#include "medspring/solve/cholesky3.hpp"
#include "medspring/solve/low_rank_correction.hpp"
#include "medspring/solve/solver.hpp"
#include "medspring/solve/spring_kernels.hpp"
#include "medspring/solve/thread_trial.hpp"

namespace medspring {

class SymplecticEulerSolver final : public Solver {
 public:
  SymplecticEulerSolver(const SpringModel& model, const SolverOptions& options);
  StepInfo step(SimState& state, const StepLoads& loads, double dt) override;
  SolverKind kind() const override { return SolverKind::SymplecticEuler; }

 private:
  const SpringModel& m_model;
  SpringKernels m_kernels;
  Eigen::VectorXd m_force;
};

class ImplicitEulerSolver final : public Solver {
 public:
  ImplicitEulerSolver(const SpringModel& model, const SolverOptions& options);
  StepInfo step(SimState& state, const StepLoads& loads, double dt) override;
  SolverKind kind() const override { return SolverKind::ImplicitEuler; }

 private:
  // Phi(z) and its parts, with the damper blocks frozen at the step's start.
  double objective(const Eigen::VectorXd& z) const;
  void gradient(const Eigen::VectorXd& z, Eigen::VectorXd& g) const;
  void hessian_times(const Eigen::VectorXd& p, Eigen::VectorXd& out) const;
  void mask_fixed(Eigen::VectorXd& v) const;
  void begin_step(const SimState& s, const StepLoads& loads, double dt);
  void linearize(const Eigen::VectorXd& z, Eigen::VectorXd& diag);
  Eigen::VectorXd line_search(const Eigen::VectorXd& z, const Eigen::VectorXd& dz,
                              const Eigen::VectorXd& g) const;

  const SpringModel& m_model;
  SolverOptions m_options;
  // Per-step data.
  double m_dt = 0;
  Eigen::VectorXd m_x0, m_inertia, m_fext;
  std::vector<Mat3> m_damper;   // per spring, at the step's start
  std::vector<Mat3> m_hessian;  // per spring, at the current iterate
  Eigen::VectorXd m_volume_u;   // the volume term's dV/dx at the current iterate, and its K / V0
  double m_volume_coef = 0;
  mutable Eigen::VectorXd m_volume_force;
  std::vector<char> m_is_fixed;
};

// The volume term's part of one projective step (ProjectiveSolver::begin_volume_step).
struct VolumeStep {
  double coef = 0;    // K / V0 (0: the model has no volume term)
  double excess = 0;  // V(x) - V0, plus u . (targets - x) of the fixed points
};

// (A + coef u u^T)^-1 y from A^-1 y by Sherman-Morrison, on vectors of 3 per row.
struct RankOneUpdate {
  std::vector<double> u, w;  // u, and w = A^-1 u
  double scale = 0;          // coef / (1 + coef u . w); 0: no update
  template <class SolveA>
  void set(const std::vector<double>& u_new, double coef, const SolveA& solve_a) {
    scale = 0;
    if (!(coef > 0)) return;
    u = u_new;
    w = u;
    solve_a(w.data());
    scale = coef / (1 + coef * dot(w.data()));
  }
  double dot(const double* y) const { return dot_product(u.data(), y, u.size()); }
  // y = A^-1 r in, (A + coef u u^T)^-1 r out.
  void apply(double* y) const {
    if (scale == 0) return;
    const double uy = scale * dot(y);
    for (size_t k = 0; k < w.size(); ++k) y[k] -= uy * w[k];
  }
};

class ProjectiveSolver final : public Solver {
 public:
  ProjectiveSolver(const SpringModel& model, const SolverOptions& options);
  StepInfo step(SimState& state, const StepLoads& loads, double dt) override;
  SolverKind kind() const override { return SolverKind::Projective; }
  /// The global step in use (Auto resolved; Direct before the first step).
  GlobalStep global_step() const { return m_global; }

 private:
  // Builds (and, for the direct global step, factors) the global matrix for this step size
  // and set of fixed points.
  bool prepare(double dt, const std::vector<int>& fixed);
  void index_points(const std::vector<int>& fixed);  // m_free, m_free_index, m_fixed_index
  // The sweep's relaxation and spectral radius for this dt, from its spectrum at rest.
  void estimate_sweep_spectrum(double dt, const std::vector<double>& diag);
  void choose_global_step(double dt);  // m_global from the options and the spectrum
  void prepare_sweep(double dt, const std::vector<double>& diag);
  void prepare_direct(double dt);
  void begin_direct_step(const SimState& s, const StepLoads& loads, double dt);
  VolumeStep begin_chebyshev_step(const SimState& s, const StepLoads& loads, double dt,
                                  double speed);
  double preconditioned_sweep(const VolumeStep& vol, bool first, double omega);
  // A step whose global step is Chebyshev-extrapolated Jacobi: matrix-free, each iteration
  // one pass over the springs (their residual) and one over the points.
  StepInfo chebyshev_step(SimState& state, const StepLoads& loads, double dt);
  StepInfo direct_step(SimState& state, const StepLoads& loads, double dt);
  // SolverOptions::threads 0: the trial of this machine's cores, begun after the first prepare.
  void begin_thread_trial();
  void use_threads(int threads);  // the kernels' and factors' threads

  const SpringModel& m_model;
  SolverOptions m_options;
  int m_threads = 1;                   // in use
  std::optional<ThreadTrial> m_trial;  // where the options leave the count to the solver
  SpringKernels m_projected;           // every spring but the return springs
  // K = sum k A^T A by rows (all points), its row sums, and sum k A^T b of zero-length springs.
  std::vector<int> m_stiffness_start, m_stiffness_col;
  std::vector<double> m_stiffness_value, m_stiffness_row_sum, m_anchor;
  // Return springs per point: sum k w^2, sum c w^2 and sum k w b (3 per point).
  std::vector<double> m_return_stiffness, m_return_damping, m_return_anchor;
  double m_dt = -1;
  std::vector<int> m_fixed;                // fixed set the factor was built for
  std::vector<int> m_free;                 // free points in order
  std::vector<int> m_free_index;           // point -> row among the free points, or -1
  std::vector<int> m_fixed_index;          // point -> column among the fixed points, or -1
  Eigen::SparseMatrix<double> m_matrix;    // free x free block of the global matrix
  Eigen::SparseMatrix<double> m_coupling;  // free x fixed block of the global matrix
  Cholesky3 m_factor;
  // Chebyshev global step: per point the relaxation over S's diagonal and the residual's
  // linear part (2 per point), the Jacobi relaxation and the iteration's spectral radius for
  // this dt; per step, 4 per point: positions at the start, the constant part of the residual
  // (with the linear part's linear x), the springs' part, and the last three iterates.
  std::vector<double> m_sweep_coef;
  GlobalStep m_global = GlobalStep::Direct;
  double m_spectrum_dt = -1, m_warned_dt = -1, m_relaxation = 1, m_rho = 0;
  double m_motion_floor =
      1e-12;  // the tolerance's least motion scale (m): kMotionFloor of the organ's size
  Buffer4 m_x4, m_base4, m_z4, m_z4_prev, m_z4_next;
  // Models with an interior or a volume term: the sweep's preconditioner (S's diagonal plus the
  // interior's springs, factored over the free points, and its low-rank part: the clusters' turns
  // taken out, the volume term's rank one put in). Its vectors are kept in the factor's order, 4
  // doubles a row: P^-1 r and P^-1 V s (the low-rank part's term), and the point of each row.
  bool m_interior = false, m_preconditioned = false;
  Cholesky3 m_preconditioner;
  LowRankCorrection m_low_rank;
  Buffer4 m_solved4, m_low_rank4;
  std::vector<int> m_factor_point;
  // The volume term, linear over a step: f = -coef (V(x) - V0 + u . (z - x)) u with u = dV/dx at
  // the step's start x; its rank-one coef u u^T joins the direct step's factor (each step's u)
  // or the sweep's P (u at rest, in the low-rank part).
  // From m_x4, the step's start (4 per point).
  VolumeStep begin_volume_step(const StepLoads& loads);
  Buffer4 m_volume_u4;              // dV/dx, 4 per point
  std::vector<double> m_volume_uf;  // u over the free rows (the direct step)
  Buffer4 m_volume_u4f;             // u in the sweep's factor order (4 per row)
  RankOneUpdate m_direct_volume;
  std::vector<double> m_base, m_full, m_rhs;  // interleaved (x, y, z) per point or free row
  Eigen::MatrixX3d m_fixed_pos,
      m_start_pos;  // fixed points' targets; free points at the step's start
};

}  // namespace medspring
