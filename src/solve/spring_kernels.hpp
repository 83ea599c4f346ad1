#pragma once
// Flat, cache-friendly views of a model's springs for the solvers' inner loops (internal to
// the solve module). Springs are split by stencil size so each loop is branch-free, and every
// point knows its incident springs, so per-spring results are gathered per point in a fixed
// order: parallel loops give the same bits whatever the thread count.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "model/spring_model.hpp"

namespace medspring {

/// Springs of one stencil size in structure-of-arrays form.
struct SpringBlock {
  int size = 0;                    // points per spring (1, 2 or 3)
  bool framed = false;             // springs in frames (their target turns with the frame)
  std::vector<int> model_index;    // index into SpringModel::springs
  std::vector<int> points;         // size per spring
  std::vector<double> weights;     // size per spring
  std::vector<double> offset;      // 3 per spring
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
  /// @param only_projected keep just springs with a local step (rest length > 0, or framed)
  SpringKernels(const SpringModel& model, bool only_projected);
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
  std::vector<Mat3> m_frame_matrix, m_rotation;
  std::vector<Eigen::Quaterniond> m_quaternion;
  int m_threads = 1;
};

}  // namespace medspring
