#pragma once
// Flat, cache-friendly views of a model's springs for the solvers' inner loops (internal to
// the solve module). Springs are split by stencil size so each loop is branch-free, and every
// point knows its incident springs, so per-spring results are gathered per point in a fixed
// order: parallel loops give the same bits whatever the thread count.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "model/spring_model.hpp"
#include "solve/simd.hpp"

namespace medspring {

/// From this many points the projective step's residual loops (springs, gather, and the
/// solver's sweep over points) split over threads. Below it (10242 points measured 150 steps/s
/// on two threads against 240 on one), the gather's reads of springs the other core wrote cost
/// more than the split saves.
constexpr int kParallelResidualPoints = 20000;

/// Springs of one stencil size in structure-of-arrays form.
struct SpringBlock {
  int size = 0;                    // points per spring (1, 2 or 3)
  bool framed = false;             // springs in frames (their target turns with the frame)
  std::vector<int> model_index;    // index into SpringModel::springs
  std::vector<int> points;         // size per spring
  std::vector<double> weights;     // size per spring
  std::vector<double> offset;      // 3 per spring
  bool has_offsets = false;        // any offset nonzero
  std::vector<double> rest, stiffness, damping;
  std::vector<double> stiffness_rest;  // k L, the local step's numerator
  std::vector<int> frame;          // framed blocks: frame per spring
  std::vector<double> rest_vector; // framed blocks: 3 per spring
  int count() const { return static_cast<int>(rest.size()); }
};

/// For each point, its incident springs (their index in the flat per-spring buffer, blocks one
/// after another) and with what weight.
struct Incidence {
  std::vector<int> start;   // n + 1
  std::vector<int> spring;  // 3 values per spring in the buffer
  std::vector<double> weight;
};

class SpringKernels {
 public:
  /// @param skip_anchors leave out the return springs (one point, no rest length, no frame):
  /// linear pulls toward a fixed point, which the projective solver takes per point
  SpringKernels(const SpringModel& model, bool skip_anchors);
  const std::vector<SpringBlock>& blocks() const { return m_blocks; }
  int threads() const { return m_threads; }
  void set_threads(int threads) { m_threads = threads < 1 ? 1 : threads; }

  /// Per-spring vectors (the flat buffer) -> out_i += sum over incident springs of w * v_s.
  void gather(const double* per_spring, double* out) const;

  /// Elastic and damper forces (along each spring or isotropic) into per-spring buffers,
  /// then gathered into f (3n, added).
  void add_forces(const double* x, const double* v, DamperMode mode, double* f);

  /// Projective local step: per spring k p with p = L d / |d| (framed: p = R d0), gathered
  /// into rhs (the offsets' - k b are constant: the solver adds them once per step).
  /// `refine`: start the frames' rotations from the last call's (between iterations of one
  /// step) instead of computing them afresh.
  void add_projections(const double* z, double* rhs, bool refine = false);

  /// Once per step, before residual(): positions at the step's start x (4 per point, the
  /// fourth unused) and 1/dt, for each spring's k + c/dt and (c/dt) d(x).
  void begin_residual_step(const double* x4, double inv_dt);
  /// The springs' part of the projective step's residual at z (4 per point): out_i (4 per
  /// point, overwritten) = sum over incident springs of w (k p - (k + c/dt) d(z) + (c/dt) d(x)),
  /// with p the spring's local step (L d/|d|, or R d0 in a frame). `refine` as for add_projections.
  void residual(const double* z4, double* out4, bool refine);

 private:
  std::vector<SpringBlock> m_blocks;
  Incidence m_incidence;
  std::vector<double> m_buffer;  // 3 per spring, block after block
  std::vector<double> m_scratch; // |d|^2 per spring of the largest block
  std::vector<double> m_scale;   // per spring: the local step's factor on its buffer entry
  void gather_scaled(const double* per_spring, const double* scale, double* out) const;
  std::vector<int> m_block_start;  // first spring of each block in the buffer
  // Frames: each one's F = sum k d d0^T, its rotation, and the rotation as a quaternion.
  void update_rotations(const double* x, bool refine);
  void solve_rotations(bool refine);  // from m_frame_matrix
  // The residual's per-spring data: 4 doubles per spring (d, then the spring's term), its
  // k + c/dt, and (c/dt) d(x) at the step's start where any spring has a damper.
  Buffer4 m_buffer4, m_damped4;
  std::vector<double> m_stiffness_damped;
  bool m_has_dampers = false;
  std::vector<Mat3> m_frame_matrix, m_rotation;
  std::vector<Eigen::Quaterniond> m_quaternion;
  int m_threads = 1;
};

}  // namespace medspring
