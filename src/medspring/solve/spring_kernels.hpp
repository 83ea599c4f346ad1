#pragma once
// Flat, cache-friendly views of a model's springs for the solvers' inner loops (internal to
// the solve module). Springs are split by stencil size so each loop is branch-free, and every
// point knows its incident springs, so per-spring results are gathered per point in a fixed
// order: parallel loops give the same bits whatever the thread count.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "medspring/model/spring_model.hpp"
#include "medspring/solve/simd.hpp"

namespace medspring {

/// From this many points the projective step's residual loops (springs, gather, and the
/// solver's sweep over points) split over threads. Below it an iteration is a few microseconds,
/// and waking the other thread three times in each costs more than the split saves (642
/// points: slower on two; 2562: faster; `medspring bench --threads 1,2` shows where). Where the
/// caller leaves the count to the solver, it times the split against one thread as well.
constexpr int kParallelResidualPoints = 2000;

/// Springs of one stencil size in structure-of-arrays form.
struct SpringBlock {
  int size = 0;                  // points per spring (1, 2 or 3)
  bool clustered = false;        // springs in clusters (their target turns with the cluster)
  std::vector<int> points;       // size per spring
  std::vector<int> point_bytes;  // the same as byte offsets into a 4-per-point buffer (32 p)
  std::vector<double> weights;   // size per spring
  std::vector<double> offset;    // 3 per spring
  bool has_offsets = false;      // any offset nonzero
  // Every spring's weights are the difference (1, -1) or the midpoint's (1, -1/2, -1/2), as
  // on a surface: the residual's stencils then skip the weights' loads and products.
  bool unit_weights = false;
  std::vector<double> rest, stiffness, damping;
  std::vector<double> stiffness_rest;  // k L, the local step's numerator
  std::vector<int> cluster;            // clustered blocks: cluster per spring
  std::vector<double> rest_vector;     // clustered blocks: 3 per spring
  Buffer4 stiff_rest_vector4;          // clustered blocks: k d0, 4 per spring
  int count() const { return static_cast<int>(rest.size()); }
};

/// For each point, its incident springs (their index in the flat per-spring buffer, blocks one
/// after another) and with what weight.
struct Incidence {
  std::vector<int> start;         // n + 1
  std::vector<int> spring;        // 3 values per spring in the buffer
  std::vector<int> spring_bytes;  // the same as byte offsets into a 4-per-spring buffer
  std::vector<double> weight;
};

/// An Incidence's arrays as plain pointers, for hot loops (which store through Lane4, a type
/// that may alias anything, so they would reload a vector's pointers after every store).
struct IncidenceView {
  const int* start;
  const int* spring_bytes;
  const double* weight;
};

// Lane4 values never cross a real call (always inlined): GCC's ABI note does not apply.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
/// Point i's sum over its incidences of w g_s (g4: 4 per spring), two sums (even and odd
/// incidences) so the additions overlap, in a fixed order whatever the threads. For hot loops
/// that carry MEDSPRING_SIMD_CLONES.
__attribute__((always_inline)) inline Lane4 gather_row4(IncidenceView incidence, const double* g4,
                                                        int i) {
  Lane4 a = {0, 0, 0, 0}, b = {0, 0, 0, 0};
  const int end = incidence.start[i + 1];
  int e = incidence.start[i];
  for (; e + 1 < end; e += 2) {
    a += incidence.weight[e] * load4_at(g4, incidence.spring_bytes[e]);
    b += incidence.weight[e + 1] * load4_at(g4, incidence.spring_bytes[e + 1]);
  }
  if (e < end) a += incidence.weight[e] * load4_at(g4, incidence.spring_bytes[e]);
  return a + b;
}
#pragma GCC diagnostic pop

/// Whether SpringKernels(model, true) leaves spring `s` out as a return spring (one point, no
/// rest length, no cluster), for the projective solver to take per point: a linear pull
/// toward a fixed point, with an isotropic damper. Under DamperMode::AlongSpringEverywhere a
/// damped one stays in, so its damper acts along it.
inline bool folded_anchor(const Spring& s, DamperMode mode) {
  return s.count == 1 && s.rest <= 0 && s.cluster < 0 &&
         (s.damping == 0 || mode != DamperMode::AlongSpringEverywhere);
}

class SpringKernels {
 public:
  /// @param skip_anchors leave out the return springs that folded_anchor() names: linear
  /// pulls toward a fixed point, which the projective solver takes per point
  SpringKernels(const SpringModel& model, bool skip_anchors);
  const std::vector<SpringBlock>& blocks() const { return m_blocks; }
  int threads() const { return m_threads; }
  void set_threads(int threads) { m_threads = threads < 1 ? 1 : threads; }

  /// Per-spring vectors (the flat buffer) -> out_i += sum over incident springs of w * v_s.
  void gather(const double* per_spring, double* out) const;

  /// Elastic and damper forces (along each spring or isotropic) into per-spring buffers,
  /// then gathered into f (3n, added).
  void add_forces(const double* x, const double* v, DamperMode mode, double* f);

  /// Projective local step: per spring k p with p = L d / |d| (clustered: p = R d0), and q
  /// (begin_along_spring_dampers()) where the dampers act along the springs, gathered into rhs
  /// (the offsets' - k b are constant: the solver adds them once per step).
  /// `refine`: start the clusters' rotations from the last call's (between iterations of one
  /// step) or start_rotations_from()'s, instead of computing them afresh; a cluster whose
  /// refinement does not converge in three Newton steps is computed afresh.
  void add_projections(const double* z, double* rhs, bool refine = false);

  /// Whether the projective step keeps the dampers along their springs
  /// (DamperMode::AlongSpringEverywhere, and some spring has a damper).
  bool along_spring_dampers() const { return m_along; }
  /// Once per step, before add_projections() where along_spring_dampers() (begin_residual_step()
  /// does it for residual()): from
  /// the positions at the step's start x (4 per point, the fourth unused) and 1/dt, each damper's
  /// direction n0 (d(x)/|d(x)|), frozen over the step as implicit Euler freezes it. Backward
  /// Euler's damper is then (c/dt) n0 n0^T (d(z) - d(x)); the global matrix keeps (c/dt) A^T A
  /// (isotropic, constant), and the residual and the local step give back each spring's
  ///     q = (c/dt) (d(z) - (n0 . d(z)) n0),
  /// the isotropic damper's part across the spring. A damper whose spring has no length at the
  /// step's start has no direction and stays isotropic (q = 0).
  void begin_along_spring_dampers(const double* x4, double inv_dt);
  /// Once per step, before residual(): from the positions at the step's start x (4 per point,
  /// the fourth unused) and 1/dt, each spring's k + c/dt, and the dampers' part of the
  /// residual, sum over incident springs of w (c/dt) d(x), added to base4 (4 per point); where
  /// along_spring_dampers(), also begin_along_spring_dampers()'s directions.
  void begin_residual_step(const double* x4, double inv_dt, double* base4);
  /// The springs' part of the projective step's residual at z (4 per point) but for the
  /// dampers' constant part: out_i (4 per point, overwritten) = sum over incident springs of
  /// w g_s, g_s = k p - (k + c/dt) d(z) (+ q where the dampers act along the springs), with p
  /// the spring's local step (L d/|d|, or R d0 in a cluster). `refine` as for add_projections.
  void residual(const double* z4, double* out4, bool refine);
  /// residual()'s first half, for callers that gather per point themselves (gather_row4):
  /// each spring's g_s into terms4() (4 per spring).
  void spring_terms(const double* z4, bool refine);
  const double* terms4() const { return m_buffer4.data(); }
  /// The clusters' rotations from the last spring_terms(), residual() or add_projections().
  const std::vector<Mat3>& rotations() const { return m_rotation; }
  /// The next refining call starts its rotations from q (4 per cluster: a quaternion's w, x, y,
  /// z), as a step's first iteration does from the last step's (SimState::cluster_rotations).
  /// False, changing nothing, where q is not 4 per cluster or not unit quaternions.
  bool start_rotations_from(const Eigen::VectorXd& q);
  /// The clusters' rotations as quaternions, 4 per cluster, into q.
  void save_rotations(Eigen::VectorXd& q) const;
  IncidenceView incidence() const {
    return {m_incidence.start.data(), m_incidence.spring_bytes.data(), m_incidence.weight.data()};
  }

 private:
  std::vector<SpringBlock> m_blocks;
  Incidence m_incidence;
  std::vector<double> m_buffer;   // 3 per spring, block after block
  std::vector<double> m_scratch;  // |d|^2 per spring of the largest block
  std::vector<double> m_scale;    // per spring: the local step's factor on its buffer entry
  void gather_scaled(const double* per_spring, const double* scale, double* out) const;
  std::vector<int> m_block_start;  // first spring of each block in the buffer
  // Clusters: each one's F = sum k d d0^T, its rotation, and the rotation as a quaternion.
  void update_rotations(const double* x, bool refine);
  void solve_rotations(bool refine);  // from m_cluster_matrix
  // The residual's per-spring data: 4 doubles per spring (d, then the spring's term) and its
  // k + c/dt.
  Buffer4 m_buffer4;
  std::vector<double> m_stiffness_damped;
  double m_stiffness_damped_inv_dt = -1;  // the 1/dt m_stiffness_damped was computed for
  bool m_has_dampers = false;
  // Dampers along their springs (begin_along_spring_dampers): per spring a = sqrt(c/dt) n0 (4
  // per spring) and e = c/dt where n0 exists (0 where it does not), so q = e d - (a . d) a;
  // and the residual's k + c/dt - e.
  bool m_along = false;
  Buffer4 m_damper_axis4;
  std::vector<double> m_damper_rate, m_stiffness_damped_along;
  void keep_dampers_along(DamperMode mode);  // sets m_along and its buffers
  // Block b's q into its local step's buffer: out = scale out + q, scale = 1. Plain blocks
  // take d(z) from `out` (len2: the block's |d|^2, as its local step left them), clustered
  // ones (len2 null) from z.
  void add_damper_splits(int b, const double* z, const double* len2, double* out,
                         double* scale) const;
  // The dampers' matrix C = sum c A^T A by rows, 32-byte column offsets into a 4-per-point
  // buffer, and each point's sum w c b (4 per point): begin_residual_step's sum w c d(x) is
  // then C x + that, one pass over the points instead of a pass over the springs and a gather.
  struct DamperRows {
    std::vector<int> start, column_bytes;
    std::vector<double> value;
    Buffer4 offset4;
  };
  DamperRows m_damper_rows;
  void index_dampers();
  std::vector<Mat3> m_cluster_matrix, m_rotation;
  Buffer4 m_cluster4, m_rotation4;  // the residual's F and R by columns, 3 Lane4 per cluster
  std::vector<Eigen::Quaterniond> m_quaternion;
  int m_threads = 1;
};

}  // namespace medspring
