#include "solve/spring_kernels.hpp"

#include <algorithm>
#include <cmath>

#include "model/frame_rotation.hpp"

namespace medspring {

namespace {
// Below this many springs (or points) a second thread costs more to wake than it saves.
constexpr int kParallelSprings = 20000;

// f(0) ... f(count - 1), split over `threads` when `parallel`; serially without entering
// OpenMP at all (a team of one still costs a runtime call per loop, and these loops are short).
template <class F>
inline void for_each_index(int count, bool parallel, int threads, const F& f) {
  if (!parallel || threads < 2) {
    for (int i = 0; i < count; ++i) f(i);
    return;
  }
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int i = 0; i < count; ++i) f(i);
}
}  // namespace

SpringKernels::SpringKernels(const SpringModel& model, bool only_projected) {
  // Blocks 0-2: plain springs of 1-3 points; 3-5: framed springs of 1-3 points.
  m_blocks.resize(6);
  for (int b = 0; b < 6; ++b) {
    m_blocks[b].size = b % 3 + 1;
    m_blocks[b].framed = b >= 3;
  }
  for (size_t s = 0; s < model.springs.size(); ++s) {
    const Spring& sp = model.springs[s];
    if (only_projected && sp.rest <= 0 && sp.frame < 0) continue;
    SpringBlock& blk = m_blocks[sp.count - 1 + (sp.frame >= 0 ? 3 : 0)];
    if (blk.framed) {
      blk.frame.push_back(sp.frame);
      blk.rest_vector.insert(blk.rest_vector.end(), {sp.rest_vector.x(), sp.rest_vector.y(), sp.rest_vector.z()});
    }
    blk.model_index.push_back(static_cast<int>(s));
    for (int k = 0; k < sp.count; ++k) {
      blk.points.push_back(sp.points[k]);
      blk.weights.push_back(sp.weights[k]);
    }
    blk.offset.insert(blk.offset.end(), {sp.offset.x(), sp.offset.y(), sp.offset.z()});
    blk.rest.push_back(sp.rest);
    blk.stiffness.push_back(sp.stiffness);
    blk.stiffness_rest.push_back(sp.stiffness * sp.rest);
    blk.damping.push_back(sp.damping);
  }
  const int n = model.num_points();
  std::vector<int> count(n + 1, 0);
  for (const SpringBlock& blk : m_blocks)
    for (int p : blk.points) ++count[p + 1];
  m_incidence.start.assign(n + 1, 0);
  for (int i = 0; i < n; ++i) m_incidence.start[i + 1] = m_incidence.start[i] + count[i + 1];
  const int total = m_incidence.start[n];
  m_incidence.spring.resize(total);
  m_incidence.weight.resize(total);
  const int nb = static_cast<int>(m_blocks.size());
  m_block_start.assign(nb + 1, 0);
  for (int b = 0; b < nb; ++b) m_block_start[b + 1] = m_block_start[b] + m_blocks[b].count();
  std::vector<int> fill(m_incidence.start.begin(), m_incidence.start.end() - 1);
  for (int b = 0; b < nb; ++b) {
    const SpringBlock& blk = m_blocks[b];
    for (int s = 0; s < blk.count(); ++s)
      for (int k = 0; k < blk.size; ++k) {
        const int p = blk.points[s * blk.size + k];
        const int at = fill[p]++;
        m_incidence.spring[at] = m_block_start[b] + s;
        m_incidence.weight[at] = blk.weights[s * blk.size + k];
      }
  }
  m_buffer.assign(3 * static_cast<size_t>(m_block_start[nb]), 0.0);
  int largest = 0;
  for (const SpringBlock& blk : m_blocks) largest = std::max(largest, blk.count());
  m_scratch.assign(static_cast<size_t>(largest), 0.0);
  m_scale.assign(static_cast<size_t>(m_block_start[nb]), 0.0);
  m_frame_matrix.assign(model.frames, Mat3::Zero());
  m_rotation.assign(model.frames, Mat3::Identity());
  m_quaternion.assign(model.frames, Eigen::Quaterniond::Identity());
}

void SpringKernels::update_rotations(const double* x, bool refine) {
  if (m_rotation.empty()) return;
  for (Mat3& F : m_frame_matrix) F.setZero();
  for (int b = 3; b < 6; ++b) {
    const SpringBlock& blk = m_blocks[b];
    for (int s = 0; s < blk.count(); ++s) {
      Vec3 d(blk.offset.data() + 3 * s);
      for (int k = 0; k < blk.size; ++k) d += blk.weights[blk.size * s + k] * Vec3(x + 3 * blk.points[blk.size * s + k]);
      m_frame_matrix[blk.frame[s]] += blk.stiffness[s] * d * Vec3(blk.rest_vector.data() + 3 * s).transpose();
    }
  }
  for (size_t f = 0; f < m_rotation.size(); ++f) {
    if (refine) {
      // A few axis-angle steps from the last iterate's rotation, which is already close.
      refine_rotation(m_frame_matrix[f], m_quaternion[f], 3);
      m_rotation[f] = m_quaternion[f].toRotationMatrix();
    } else {
      m_rotation[f] = best_rotation(m_frame_matrix[f]);
      m_quaternion[f] = Eigen::Quaterniond(m_rotation[f]);
    }
  }
}

void SpringKernels::gather(const double* per_spring, double* out) const { gather_scaled(per_spring, nullptr, out); }

void SpringKernels::gather_scaled(const double* per_spring, const double* scale, double* out) const {
  const int n = static_cast<int>(m_incidence.start.size()) - 1;
  for_each_index(n, n >= kParallelSprings, m_threads, [&](int i) {
    // Two sums per component, even and odd incidences, so the additions do not wait on each
    // other; the order is fixed per point, so threads do not change the bits.
    double a[2][3] = {{0, 0, 0}, {0, 0, 0}};
    const int begin = m_incidence.start[i], end = m_incidence.start[i + 1];
    const auto add = [&](int e, double* acc) {
      const int sp = m_incidence.spring[e];
      const double w = scale ? m_incidence.weight[e] * scale[sp] : m_incidence.weight[e];
      const double* q = per_spring + 3 * static_cast<size_t>(sp);
      for (int c = 0; c < 3; ++c) acc[c] += w * q[c];
    };
    int e = begin;
    for (; e + 1 < end; e += 2) {
      add(e, a[0]);
      add(e + 1, a[1]);
    }
    if (e < end) add(e, a[0]);
    for (int c = 0; c < 3; ++c) out[3 * i + c] += a[0][c] + a[1][c];
  });
}

namespace {

// d = sum w_k x_{p_k} (+ b when `Offset`) for spring s of a block of stencil size N: positions
// give the spring's vector, velocities its rate of change. N is a template parameter so the
// loop unrolls; these loops are the solvers' hottest.
template <int N, bool Offset>
inline void stencil(const SpringBlock& blk, int s, const double* x, double d[3]) {
  const int* pts = blk.points.data() + N * s;
  const double* w = blk.weights.data() + N * s;
  if constexpr (Offset) {
    const double* b = blk.offset.data() + 3 * s;
    d[0] = b[0];
    d[1] = b[1];
    d[2] = b[2];
  } else {
    d[0] = d[1] = d[2] = 0.0;
  }
  for (int k = 0; k < N; ++k) {
    const double* p = x + 3 * pts[k];
    d[0] += w[k] * p[0];
    d[1] += w[k] * p[1];
    d[2] += w[k] * p[2];
  }
}

template <int N>
void forces_of_block(const SpringBlock& blk, const double* x, const double* v, DamperMode mode, double* out,
                     int threads) {
  const int count = blk.count();
  const double* rest = blk.rest.data();
  const double* stiff = blk.stiffness.data();
  const double* damp = blk.damping.data();
  for_each_index(count, count >= kParallelSprings, threads, [&](int s) {
    double d[3];
    stencil<N, true>(blk, s, x, d);
    // Branch-free: one square root and one division per spring, so the loop pipelines.
    // A spring of zero length (to 1e-24 m^2) has no elastic direction.
    const double len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    const double inv = len2 > 1e-24 ? 1.0 / std::sqrt(len2) : 0.0;
    const double L = rest[s], k = stiff[s];
    // Force on the stencil vector: -k (|d| - L) d/|d| = -k (1 - L/|d|) d (zero-length: -k d).
    const double scale = L == 0 ? -k : (len2 > 1e-24 ? -k * (1.0 - L * inv) : 0.0);
    double g[3] = {scale * d[0], scale * d[1], scale * d[2]};
    const double c = damp[s];
    if (v) {
      double dv[3];
      stencil<N, false>(blk, s, v, dv);
      if (mode == DamperMode::Isotropic || inv == 0.0) {  // no direction: isotropic, as the reference does
        g[0] -= c * dv[0];
        g[1] -= c * dv[1];
        g[2] -= c * dv[2];
      } else {
        const double rate = c * (d[0] * dv[0] + d[1] * dv[1] + d[2] * dv[2]) * inv * inv;
        g[0] -= rate * d[0];
        g[1] -= rate * d[1];
        g[2] -= rate * d[2];
      }
    }
    out[3 * s] = g[0];
    out[3 * s + 1] = g[1];
    out[3 * s + 2] = g[2];
  });
}

// r_s = k L / |d| from |d|^2 (0 for a spring of no length): the local step's square roots and
// divisions, alone in a loop over contiguous arrays so they run four (AVX2) at a time.
#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)
__attribute__((target_clones("avx2", "default")))
#endif
void projection_scales(const double* __restrict len2, const double* __restrict stiffness_rest, int count,
                       double* __restrict r) {
  for (int s = 0; s < count; ++s) {
    const double l2 = len2[s];
    const double scale = stiffness_rest[s] / std::sqrt(l2 > 1e-24 ? l2 : 1.0);
    r[s] = l2 > 1e-24 ? scale : 0.0;
  }
}

// The local step of plain springs: p = L d/|d| (the spring's vector projected onto its rest
// length) as d (into `out`, 3 per spring) and k L/|d| (into `scale`), so the gather adds
// w k p. Two passes: the stencils (gathers), then the scales (vectorised). A spring of no
// length projects along x.
template <int N>
void projections_of_block(const SpringBlock& blk, const double* z, double* out, double* scale, double* len2, int threads) {
  const int count = blk.count();
  if (count == 0) return;
  for_each_index(count, count >= kParallelSprings, threads, [&](int s) {
    double* d = out + 3 * s;
    stencil<N, true>(blk, s, z, d);
    len2[s] = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
  });
  projection_scales(len2, blk.stiffness_rest.data(), count, scale);
  for (int s = 0; s < count; ++s)
    if (!(len2[s] > 1e-24)) {
      out[3 * s] = 1;
      out[3 * s + 1] = out[3 * s + 2] = 0;
      scale[s] = blk.stiffness_rest[s];
    }
}

// Framed springs: the elastic force pulls d toward R d0 (R its frame's rotation); dampers as
// for plain springs.
void framed_forces(const SpringBlock& blk, const std::vector<Mat3>& R, const double* x, const double* v, DamperMode mode,
                   double* out) {
  for (int s = 0; s < blk.count(); ++s) {
    Vec3 d(blk.offset.data() + 3 * s), dv = Vec3::Zero();
    for (int k = 0; k < blk.size; ++k) {
      const int p = blk.points[blk.size * s + k];
      const double w = blk.weights[blk.size * s + k];
      d += w * Vec3(x + 3 * p);
      if (v) dv += w * Vec3(v + 3 * p);
    }
    Vec3 g = -blk.stiffness[s] * (d - R[blk.frame[s]] * Vec3(blk.rest_vector.data() + 3 * s));
    const double len2 = d.squaredNorm();
    if (v) g -= blk.damping[s] * (mode == DamperMode::Isotropic || len2 <= 1e-24 ? dv : Vec3(d * (d.dot(dv) / len2)));
    Eigen::Map<Vec3>(out + 3 * s) = g;
  }
}

// Framed springs: p = R d0 (into `out`) and k (into `scale`).
void framed_projections(const SpringBlock& blk, const std::vector<Mat3>& R, double* out, double* scale) {
  for (int s = 0; s < blk.count(); ++s) {
    Eigen::Map<Vec3>(out + 3 * s) = R[blk.frame[s]] * Vec3(blk.rest_vector.data() + 3 * s);
    scale[s] = blk.stiffness[s];
  }
}

}  // namespace

void SpringKernels::add_forces(const double* x, const double* v, DamperMode mode, double* f) {
  double* out = m_buffer.data();
  forces_of_block<1>(m_blocks[0], x, v, mode, out + 3 * m_block_start[0], m_threads);
  forces_of_block<2>(m_blocks[1], x, v, mode, out + 3 * m_block_start[1], m_threads);
  forces_of_block<3>(m_blocks[2], x, v, mode, out + 3 * m_block_start[2], m_threads);
  if (!m_rotation.empty()) {
    update_rotations(x, false);
    for (int b = 3; b < 6; ++b) framed_forces(m_blocks[b], m_rotation, x, v, mode, out + 3 * m_block_start[b]);
  }
  gather(m_buffer.data(), f);
}

void SpringKernels::add_projections(const double* z, double* rhs, bool refine) {
  if (!m_rotation.empty()) update_rotations(z, refine);
  double* out = m_buffer.data();
  double* scale = m_scale.data();
  double* len2 = m_scratch.data();
  projections_of_block<1>(m_blocks[0], z, out + 3 * m_block_start[0], scale + m_block_start[0], len2, m_threads);
  projections_of_block<2>(m_blocks[1], z, out + 3 * m_block_start[1], scale + m_block_start[1], len2, m_threads);
  projections_of_block<3>(m_blocks[2], z, out + 3 * m_block_start[2], scale + m_block_start[2], len2, m_threads);
  for (int b = 3; b < 6; ++b) framed_projections(m_blocks[b], m_rotation, out + 3 * m_block_start[b], scale + m_block_start[b]);
  gather_scaled(out, scale, rhs);
}

}  // namespace medspring
