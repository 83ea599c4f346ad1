#include "solve/spring_kernels.hpp"

#include <algorithm>
#include <cmath>
#if defined(__x86_64__)
#include <xmmintrin.h>
#endif

#include "model/frame_rotation.hpp"
#include "solve/simd.hpp"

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

SpringKernels::SpringKernels(const SpringModel& model, bool skip_anchors) {
  // Blocks 0-2: plain springs of 1-3 points; 3-5: framed springs of 1-3 points.
  m_blocks.resize(6);
  for (int b = 0; b < 6; ++b) {
    m_blocks[b].size = b % 3 + 1;
    m_blocks[b].framed = b >= 3;
  }
  for (size_t s = 0; s < model.springs.size(); ++s) {
    const Spring& sp = model.springs[s];
    if (skip_anchors && sp.count == 1 && sp.rest <= 0 && sp.frame < 0) continue;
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
    blk.has_offsets = blk.has_offsets || sp.offset != Vec3::Zero();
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
  m_buffer4.assign(4 * static_cast<size_t>(m_block_start[nb]), 0.0);
  m_stiffness_damped.assign(static_cast<size_t>(m_block_start[nb]), 0.0);
  for (const SpringBlock& blk : m_blocks)
    m_has_dampers = m_has_dampers || std::any_of(blk.damping.begin(), blk.damping.end(), [](double c) { return c != 0; });
  if (m_has_dampers) m_damped4.assign(m_buffer4.size(), 0.0);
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
  solve_rotations(refine);
}

void SpringKernels::solve_rotations(bool refine) {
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
MEDSPRING_SIMD_CLONES void projection_scales(const double* __restrict len2, const double* __restrict stiffness_rest, int count,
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

namespace {

// The residual's hot loops work on four doubles per point and per spring (Lane4), so each
// point is one AVX load; they are free functions over a range, cloned for AVX2.

// f(begin, end) over [0, count), in `threads` even chunks when `parallel`.
template <class F>
inline void for_each_range(int count, bool parallel, int threads, const F& f) {
  if (!parallel || threads < 2) {
    f(0, count);
    return;
  }
#pragma omp parallel for schedule(static, 1) num_threads(threads)
  for (int t = 0; t < threads; ++t)
    f(static_cast<int>(static_cast<long>(count) * t / threads), static_cast<int>(static_cast<long>(count) * (t + 1) / threads));
}

// d = b + sum w_k z_{p_k} for springs [begin, end) of stencil size N (4 per point in, 4 per
// spring out), and |d|^2 per spring. Surface springs have no offset b: `Offset` skips its loads.
template <int N, bool Offset>
MEDSPRING_SIMD_CLONES void stencils4(const int* pts, const double* w, const double* b, const double* z4, int begin,
                                     int end, double* d4, double* len2) {
  for (int s = begin; s < end; ++s) {
    Lane4 d = w[N * s] * load4(z4 + 4 * static_cast<size_t>(pts[N * s]));
    for (int k = 1; k < N; ++k) d += w[N * s + k] * load4(z4 + 4 * static_cast<size_t>(pts[N * s + k]));
    if constexpr (Offset) d += Lane4{b[3 * s], b[3 * s + 1], b[3 * s + 2], 0.0};
    store4(d4 + 4 * static_cast<size_t>(s), d);
    const Lane4 q = d * d;
    len2[s] = q[0] + q[1] + q[2];
  }
}

// The stencils of springs [begin, end) of `blk`.
void stencils(const SpringBlock& blk, const double* z4, int begin, int end, double* d4, double* len2) {
  using Kernel = void (*)(const int*, const double*, const double*, const double*, int, int, double*, double*);
  static constexpr Kernel kernels[2][3] = {{stencils4<1, false>, stencils4<2, false>, stencils4<3, false>},
                                           {stencils4<1, true>, stencils4<2, true>, stencils4<3, true>}};
  kernels[blk.has_offsets][blk.size - 1](blk.points.data(), blk.weights.data(), blk.offset.data(), z4, begin, end, d4,
                                          len2);
}

// 1/sqrt(l2) for four values at once: the single-precision estimate (12 bits; SSE, so every
// x86-64 has it) and two Newton steps (24 bits, then 48: a relative error near 1e-14, far
// below the iteration's own), several times cheaper than a square root and a division.
inline __attribute__((always_inline)) Lane4 inverse_sqrt4(Lane4 l2) {
#if defined(__x86_64__)
  typedef float Float4 __attribute__((vector_size(16)));
  const __m128 estimate = _mm_rsqrt_ps(reinterpret_cast<__m128>(__builtin_convertvector(l2, Float4)));
  Lane4 y = __builtin_convertvector(reinterpret_cast<Float4>(estimate), Lane4);
#else
  Lane4 y;
  for (int a = 0; a < 4; ++a) y[a] = 1.0 / std::sqrt(l2[a]);
#endif
  const Lane4 half = 0.5 * l2;
  y = y * (1.5 - half * y * y);
  y = y * (1.5 - half * y * y);
  return y;
}

// The residual's spring term g = (k L/|d| - (k + c/dt)) d + (c/dt) d(x) in place of d: the
// scales four springs at a time, then the terms. A spring of no length projects along x (k L e_x).
MEDSPRING_SIMD_CLONES void residual_terms(const double* __restrict len2, const double* __restrict stiffness_rest,
                                          const double* __restrict stiffness_damped, const double* __restrict damped4,
                                          int count, double* __restrict scale, double* __restrict d4) {
  typedef long Mask4 __attribute__((vector_size(32)));
  const auto four = [](const double* l2p, const double* klp, const double* kcp, double* out) {
    const Lane4 l2 = load4(l2p), one = {1, 1, 1, 1}, tiny = {1e-24, 1e-24, 1e-24, 1e-24};
    const Mask4 ok = l2 > tiny;  // else no direction: 1/|d| taken as 0
    const Lane4 safe = reinterpret_cast<Lane4>((reinterpret_cast<Mask4>(l2) & ok) | (reinterpret_cast<Mask4>(one) & ~ok));
    const Lane4 projected = load4(klp) * inverse_sqrt4(safe);
    store4(out, reinterpret_cast<Lane4>(reinterpret_cast<Mask4>(projected) & ok) - load4(kcp));
  };
  int s0 = 0;
  for (; s0 + 4 <= count; s0 += 4) four(len2 + s0, stiffness_rest + s0, stiffness_damped + s0, scale + s0);
  if (s0 < count) {  // the last few, padded to four
    double l2[4] = {1, 1, 1, 1}, kl[4] = {0, 0, 0, 0}, kc[4] = {0, 0, 0, 0}, r[4];
    for (int a = 0; s0 + a < count; ++a) {
      l2[a] = len2[s0 + a];
      kl[a] = stiffness_rest[s0 + a];
      kc[a] = stiffness_damped[s0 + a];
    }
    four(l2, kl, kc, r);
    for (int a = 0; s0 + a < count; ++a) scale[s0 + a] = r[a];
  }
  for (int s = 0; s < count; ++s) {
    double* g = d4 + 4 * static_cast<size_t>(s);
    Lane4 v = scale[s] * load4(g);
    if (damped4) v += load4(damped4 + 4 * static_cast<size_t>(s));
    if (!(len2[s] > 1e-24)) v[0] += stiffness_rest[s];
    store4(g, v);
  }
}

// out_i = sum over point i's incidences of w g_s, for points [begin, end): two sums (even and
// odd incidences) so the additions overlap, in a fixed order per point whatever the threads.
MEDSPRING_SIMD_CLONES void gather_rows4(const int* start, const int* spring, const double* weight, const double* g4,
                                        int begin, int end, double* out4) {
  for (int i = begin; i < end; ++i) {
    Lane4 a = {0, 0, 0, 0}, b = {0, 0, 0, 0};
    int e = start[i];
    for (; e + 1 < start[i + 1]; e += 2) {
      a += weight[e] * load4(g4 + 4 * static_cast<size_t>(spring[e]));
      b += weight[e + 1] * load4(g4 + 4 * static_cast<size_t>(spring[e + 1]));
    }
    if (e < start[i + 1]) a += weight[e] * load4(g4 + 4 * static_cast<size_t>(spring[e]));
    store4(out4 + 4 * static_cast<size_t>(i), a + b);
  }
}

}  // namespace

void SpringKernels::begin_residual_step(const double* x4, double inv_dt) {
  for (size_t b = 0; b < m_blocks.size(); ++b) {
    const SpringBlock& blk = m_blocks[b];
    double* kc = m_stiffness_damped.data() + m_block_start[b];
    for (int s = 0; s < blk.count(); ++s) kc[s] = blk.stiffness[s] + blk.damping[s] * inv_dt;
  }
  if (!m_has_dampers) return;
  const bool parallel = static_cast<int>(m_incidence.start.size()) - 1 >= kParallelResidualPoints;
  // (c/dt) d(x): the dampers pull d(z) back toward the spring's vector at the step's start.
  for (size_t b = 0; b < m_blocks.size(); ++b) {
    const SpringBlock& blk = m_blocks[b];
    double* out = m_damped4.data() + 4 * static_cast<size_t>(m_block_start[b]);
    for_each_range(blk.count(), parallel, m_threads,
                   [&](int begin, int end) { stencils(blk, x4, begin, end, out, m_scratch.data()); });
    for (int s = 0; s < blk.count(); ++s)
      for (int a = 0; a < 4; ++a) out[4 * s + a] *= blk.damping[s] * inv_dt;
  }
}

void SpringKernels::residual(const double* z4, double* out4, bool refine) {
  const int n = static_cast<int>(m_incidence.start.size()) - 1;
  double* len2 = m_scratch.data();
  for (int b = 0; b < 3; ++b) {
    const SpringBlock& blk = m_blocks[b];
    if (blk.count() == 0) continue;
    const size_t first = m_block_start[b];
    double* g4 = m_buffer4.data() + 4 * first;
    const double* damped4 = m_has_dampers ? m_damped4.data() + 4 * first : nullptr;
    for_each_range(blk.count(), n >= kParallelResidualPoints, m_threads, [&](int begin, int end) {
      stencils(blk, z4, begin, end, g4, len2);
      residual_terms(len2 + begin, blk.stiffness_rest.data() + begin, m_stiffness_damped.data() + first + begin,
                     damped4 ? damped4 + 4 * static_cast<size_t>(begin) : nullptr, end - begin,
                     m_scale.data() + first + begin, g4 + 4 * static_cast<size_t>(begin));
    });
  }
  if (!m_rotation.empty()) {
    // Framed springs: their vectors d first, which give the frames' F = sum k d d0^T and so
    // their rotations, then g = k R d0 - (k + c/dt) d + (c/dt) d(x).
    for (Mat3& F : m_frame_matrix) F.setZero();
    for (int b = 3; b < 6; ++b) {
      const SpringBlock& blk = m_blocks[b];
      double* g4 = m_buffer4.data() + 4 * static_cast<size_t>(m_block_start[b]);
      for_each_range(blk.count(), n >= kParallelResidualPoints, m_threads,
                     [&](int begin, int end) { stencils(blk, z4, begin, end, g4, len2); });
      for (int s = 0; s < blk.count(); ++s)
        m_frame_matrix[blk.frame[s]] += blk.stiffness[s] * Vec3(g4 + 4 * s) * Vec3(blk.rest_vector.data() + 3 * s).transpose();
    }
    solve_rotations(refine);
    for (int b = 3; b < 6; ++b) {
      const SpringBlock& blk = m_blocks[b];
      const size_t first = m_block_start[b];
      double* g4 = m_buffer4.data() + 4 * first;
      const double* kc = m_stiffness_damped.data() + first;
      for (int s = 0; s < blk.count(); ++s) {
        const Vec3 p = blk.stiffness[s] * (m_rotation[blk.frame[s]] * Vec3(blk.rest_vector.data() + 3 * s));
        double* g = g4 + 4 * s;
        for (int a = 0; a < 3; ++a) g[a] = p[a] - kc[s] * g[a] + (m_has_dampers ? m_damped4[4 * (first + s) + a] : 0.0);
      }
    }
  }
  for_each_range(n, n >= kParallelResidualPoints, m_threads, [&](int begin, int end) {
    gather_rows4(m_incidence.start.data(), m_incidence.spring.data(), m_incidence.weight.data(), m_buffer4.data(), begin,
                 end, out4);
  });
}

}  // namespace medspring
