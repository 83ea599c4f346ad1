#include "medspring/solve/spring_kernels.hpp"

#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#if defined(__x86_64__)
#include <xmmintrin.h>
#endif

#include "medspring/core/error.hpp"
#include "medspring/model/cluster_rotation.hpp"
#include "medspring/solve/simd.hpp"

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

namespace {
// Blocks 0-2: plain springs of 1-3 points; 3-5: clustered springs of 1-3 points.
std::vector<SpringBlock> gather_blocks(const SpringModel& model, bool skip_anchors) {
  std::vector<SpringBlock> blocks(6);
  for (int b = 0; b < 6; ++b) {
    blocks[b].size = b % 3 + 1;
    blocks[b].clustered = b >= 3;
  }
  for (size_t s = 0; s < model.springs.size(); ++s) {
    const Spring& sp = model.springs[s];
    if (skip_anchors && folded_anchor(sp, model.damper_mode)) continue;
    SpringBlock& blk = blocks[sp.count - 1 + (sp.cluster >= 0 ? 3 : 0)];
    if (blk.clustered) {
      blk.cluster.push_back(sp.cluster);
      blk.rest_vector.insert(blk.rest_vector.end(),
                             {sp.rest_vector.x(), sp.rest_vector.y(), sp.rest_vector.z()});
      const Vec3 kd0 = sp.stiffness * sp.rest_vector;
      blk.stiff_rest_vector4.insert(blk.stiff_rest_vector4.end(), {kd0.x(), kd0.y(), kd0.z(), 0.0});
    }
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
  return blocks;
}

// A plain spring's d and term change sign together, and so do their weights, so a two-point
// spring written (-1, 1) is stored as (1, -1) with its offset negated: one form of weights.
void unify_plain_weights(std::vector<SpringBlock>& blocks) {
  for (int b = 0; b < 3; ++b) {
    SpringBlock& blk = blocks[b];
    const int N = blk.size;
    const double midpoint[3] = {1.0, -0.5, -0.5}, difference[2] = {1.0, -1.0};
    const double* unit = N == 3 ? midpoint : difference;
    blk.unit_weights = N > 1;
    for (int s = 0; s < blk.count(); ++s) {
      double* w = blk.weights.data() + N * s;
      if (N == 2 && w[0] == -1.0 && w[1] == 1.0) {
        std::swap(blk.points[2 * s], blk.points[2 * s + 1]);
        std::swap(w[0], w[1]);
        for (int c = 0; c < 3; ++c) blk.offset[3 * s + c] = -blk.offset[3 * s + c];
      }
      blk.unit_weights = blk.unit_weights && std::equal(w, w + N, unit);
    }
  }
}

// Each block's first spring in the buffer, and each point's springs (with their weights) so the
// gather over a point's springs reads one contiguous run.
void index_springs(const std::vector<SpringBlock>& blocks, int n, Incidence& incidence,
                   std::vector<int>& block_start) {
  std::vector<int> count(n + 1, 0);
  for (const SpringBlock& blk : blocks)
    for (int p : blk.points) ++count[p + 1];
  incidence.start.assign(n + 1, 0);
  for (int i = 0; i < n; ++i) incidence.start[i + 1] = incidence.start[i] + count[i + 1];
  const int total = incidence.start[n];
  incidence.spring.resize(total);
  incidence.spring_bytes.resize(total);
  incidence.weight.resize(total);
  const int nb = static_cast<int>(blocks.size());
  block_start.assign(nb + 1, 0);
  for (int b = 0; b < nb; ++b) block_start[b + 1] = block_start[b] + blocks[b].count();
  std::vector<int> fill(incidence.start.begin(), incidence.start.end() - 1);
  for (int b = 0; b < nb; ++b) {
    const SpringBlock& blk = blocks[b];
    for (int s = 0; s < blk.count(); ++s)
      for (int k = 0; k < blk.size; ++k) {
        const int p = blk.points[s * blk.size + k];
        const int at = fill[p]++;
        incidence.spring[at] = block_start[b] + s;
        incidence.spring_bytes[at] = 32 * (block_start[b] + s);
        incidence.weight[at] = blk.weights[s * blk.size + k];
      }
  }
}
}  // namespace

SpringKernels::SpringKernels(const SpringModel& model, bool skip_anchors)
    : m_blocks(gather_blocks(model, skip_anchors)) {
  unify_plain_weights(m_blocks);
  const int n = model.num_points();
  index_springs(m_blocks, n, m_incidence, m_block_start);
  const int nb = static_cast<int>(m_blocks.size());
  if (m_block_start[nb] >= (1 << 26) || n >= (1 << 26))
    throw InputError("spring model",
                     "more than 2^26 points or springs (the solvers' byte offsets are 32-bit)");
  for (SpringBlock& blk : m_blocks)
    for (int p : blk.points) blk.point_bytes.push_back(32 * p);
  m_buffer.assign(3 * static_cast<size_t>(m_block_start[nb]), 0.0);
  int largest = 0;
  for (const SpringBlock& blk : m_blocks) largest = std::max(largest, blk.count());
  m_scratch.assign(static_cast<size_t>(largest), 0.0);
  m_scale.assign(static_cast<size_t>(m_block_start[nb]), 0.0);
  m_cluster_matrix.assign(model.clusters, Mat3::Zero());
  m_rotation.assign(model.clusters, Mat3::Identity());
  m_quaternion.assign(model.clusters, Eigen::Quaterniond::Identity());
  m_cluster4.assign(12 * static_cast<size_t>(model.clusters), 0.0);
  m_rotation4.assign(12 * static_cast<size_t>(model.clusters), 0.0);
  m_buffer4.assign(4 * static_cast<size_t>(m_block_start[nb]), 0.0);
  m_stiffness_damped.assign(static_cast<size_t>(m_block_start[nb]), 0.0);
  for (const SpringBlock& blk : m_blocks)
    m_has_dampers = m_has_dampers || std::any_of(blk.damping.begin(), blk.damping.end(),
                                                 [](double c) { return c != 0; });
  keep_dampers_along(model.damper_mode);
  if (m_has_dampers && !m_along) index_dampers();
}

void SpringKernels::index_dampers() {
  const int n = static_cast<int>(m_incidence.start.size()) - 1;
  std::vector<Eigen::Triplet<double>> t;
  m_damper_rows.offset4.assign(4 * static_cast<size_t>(n), 0.0);
  for (const SpringBlock& blk : m_blocks)
    for (int s = 0; s < blk.count(); ++s) {
      const double c = blk.damping[s];
      if (c == 0) continue;
      const int* pts = blk.points.data() + blk.size * s;
      const double* w = blk.weights.data() + blk.size * s;
      for (int a = 0; a < blk.size; ++a) {
        for (int b = 0; b < blk.size; ++b) t.emplace_back(pts[a], pts[b], c * w[a] * w[b]);
        for (int k = 0; k < 3; ++k)
          m_damper_rows.offset4[4 * static_cast<size_t>(pts[a]) + k] +=
              c * w[a] * blk.offset[3 * static_cast<size_t>(s) + k];
      }
    }
  Eigen::SparseMatrix<double, Eigen::RowMajor> C(n, n);
  C.setFromTriplets(t.begin(), t.end());
  m_damper_rows.start.assign(C.outerIndexPtr(), C.outerIndexPtr() + n + 1);
  m_damper_rows.column_bytes.resize(C.nonZeros());
  for (Eigen::Index e = 0; e < C.nonZeros(); ++e)
    m_damper_rows.column_bytes[e] = 32 * C.innerIndexPtr()[e];
  m_damper_rows.value.assign(C.valuePtr(), C.valuePtr() + C.nonZeros());
}

void SpringKernels::keep_dampers_along(DamperMode mode) {
  m_along = m_has_dampers && mode == DamperMode::AlongSpringEverywhere;
  if (!m_along) return;
  const size_t springs = m_block_start.back();
  m_damper_axis4.assign(4 * springs, 0.0);
  m_damper_rate.assign(springs, 0.0);
  m_stiffness_damped_along.assign(springs, 0.0);
}

void SpringKernels::update_rotations(const double* x, bool refine) {
  if (m_rotation.empty()) return;
  for (Mat3& F : m_cluster_matrix) F.setZero();
  for (int b = 3; b < 6; ++b) {
    const SpringBlock& blk = m_blocks[b];
    for (int s = 0; s < blk.count(); ++s) {
      Vec3 d(blk.offset.data() + 3 * s);
      for (int k = 0; k < blk.size; ++k)
        d += blk.weights[blk.size * s + k] * Vec3(x + 3 * blk.points[blk.size * s + k]);
      m_cluster_matrix[blk.cluster[s]] +=
          blk.stiffness[s] * d * Vec3(blk.rest_vector.data() + 3 * s).transpose();
    }
  }
  solve_rotations(refine);
}

bool SpringKernels::start_rotations_from(const Eigen::VectorXd& q) {
  if (m_rotation.empty() || q.size() != 4 * static_cast<Eigen::Index>(m_quaternion.size()))
    return false;
  // Unit quaternions only (a state's own are; anything else is no rotation to start from).
  for (size_t f = 0; f < m_quaternion.size(); ++f)
    if (!(std::abs(q.segment<4>(4 * f).squaredNorm() - 1) < 1e-6)) return false;
  for (size_t f = 0; f < m_quaternion.size(); ++f)
    m_quaternion[f] = Eigen::Quaterniond(q[4 * f], q[4 * f + 1], q[4 * f + 2], q[4 * f + 3]);
  return true;
}

void SpringKernels::save_rotations(Eigen::VectorXd& q) const {
  q.resize(4 * static_cast<Eigen::Index>(m_quaternion.size()));
  for (size_t f = 0; f < m_quaternion.size(); ++f) {
    const Eigen::Quaterniond& r = m_quaternion[f];
    q.segment<4>(4 * f) << r.w(), r.x(), r.y(), r.z();
  }
}

void SpringKernels::solve_rotations(bool refine) {
  for (size_t f = 0; f < m_rotation.size(); ++f) {
    // A few Newton steps from the last iterate's (or step's) rotation, which is close; afresh
    // where they do not converge (a cluster turned far within a step).
    if (refine && refine_rotation(m_cluster_matrix[f], m_quaternion[f], 3)) {
      m_rotation[f] = m_quaternion[f].toRotationMatrix();
    } else {
      m_rotation[f] = best_rotation(m_cluster_matrix[f]);
      m_quaternion[f] = Eigen::Quaterniond(m_rotation[f]);
    }
  }
}

void SpringKernels::gather(const double* per_spring, double* out) const {
  gather_scaled(per_spring, nullptr, out);
}

void SpringKernels::gather_scaled(const double* per_spring, const double* scale,
                                  double* out) const {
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
void forces_of_block(const SpringBlock& blk, const double* x, const double* v, DamperMode mode,
                     double* out, int threads) {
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
      if (mode == DamperMode::Isotropic ||
          inv == 0.0) {  // no direction: isotropic, as the reference does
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
MEDSPRING_SIMD_CLONES void projection_scales(const double* __restrict len2,
                                             const double* __restrict stiffness_rest, int count,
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
void projections_of_block(const SpringBlock& blk, const double* z, double* out, double* scale,
                          double* len2, int threads) {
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

// Clustered springs: the elastic force pulls d toward R d0 (R its cluster's rotation); dampers as
// for plain springs.
void clustered_forces(const SpringBlock& blk, const std::vector<Mat3>& R, const double* x,
                      const double* v, DamperMode mode, double* out) {
  for (int s = 0; s < blk.count(); ++s) {
    Vec3 d(blk.offset.data() + 3 * s), dv = Vec3::Zero();
    for (int k = 0; k < blk.size; ++k) {
      const int p = blk.points[blk.size * s + k];
      const double w = blk.weights[blk.size * s + k];
      d += w * Vec3(x + 3 * p);
      if (v) dv += w * Vec3(v + 3 * p);
    }
    Vec3 g = -blk.stiffness[s] * (d - R[blk.cluster[s]] * Vec3(blk.rest_vector.data() + 3 * s));
    const double len2 = d.squaredNorm();
    if (v)
      g -= blk.damping[s] *
           (mode == DamperMode::Isotropic || len2 <= 1e-24 ? dv : Vec3(d * (d.dot(dv) / len2)));
    Eigen::Map<Vec3>(out + 3 * s) = g;
  }
}

// Clustered springs: p = R d0 (into `out`) and k (into `scale`).
void clustered_projections(const SpringBlock& blk, const std::vector<Mat3>& R, double* out,
                           double* scale) {
  for (int s = 0; s < blk.count(); ++s) {
    Eigen::Map<Vec3>(out + 3 * s) = R[blk.cluster[s]] * Vec3(blk.rest_vector.data() + 3 * s);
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
    for (int b = 3; b < 6; ++b)
      clustered_forces(m_blocks[b], m_rotation, x, v, mode, out + 3 * m_block_start[b]);
  }
  gather(m_buffer.data(), f);
}

void SpringKernels::add_projections(const double* z, double* rhs, bool refine) {
  if (!m_rotation.empty()) update_rotations(z, refine);
  double* out = m_buffer.data();
  double* scale = m_scale.data();
  double* len2 = m_scratch.data();
  using Projections = void (*)(const SpringBlock&, const double*, double*, double*, double*, int);
  static constexpr Projections kPlain[3] = {projections_of_block<1>, projections_of_block<2>,
                                            projections_of_block<3>};
  for (int b = 0; b < 3; ++b) {
    kPlain[b](m_blocks[b], z, out + 3 * m_block_start[b], scale + m_block_start[b], len2,
              m_threads);
    if (m_along) add_damper_splits(b, z, len2, out, scale);  // len2: this block's
  }
  for (int b = 3; b < 6; ++b) {
    clustered_projections(m_blocks[b], m_rotation, out + 3 * m_block_start[b],
                          scale + m_block_start[b]);
    if (m_along) add_damper_splits(b, z, nullptr, out, scale);
  }
  gather_scaled(out, scale, rhs);
}

namespace {

// Plain springs [0, count): their local step (k L/|d| in scale, d in out where |d|^2 = len2 is
// not tiny) plus q = e d - (a . d) a into out, scale 1 (SpringKernels::add_damper_splits).
MEDSPRING_SIMD_CLONES void plain_damper_splits(int count, const double* __restrict len2,
                                               const double* __restrict axis4,
                                               const double* __restrict rate,
                                               double* __restrict out, double* __restrict scale) {
  for (int s = 0; s < count; ++s) {
    double* o = out + 3 * static_cast<size_t>(s);
    const double* a = axis4 + 4 * static_cast<size_t>(s);
    const double keep = len2[s] > 1e-24 ? 1.0 : 0.0;  // no length: out holds no d
    const double ad = keep * (a[0] * o[0] + a[1] * o[1] + a[2] * o[2]);
    const double f = scale[s] + keep * rate[s];
    for (int c = 0; c < 3; ++c) o[c] = f * o[c] - ad * a[c];
    scale[s] = 1;
  }
}

}  // namespace

void SpringKernels::add_damper_splits(int b, const double* z, const double* len2, double* out,
                                      double* scale) const {
  const SpringBlock& blk = m_blocks[b];
  const size_t first = m_block_start[b];
  if (len2) {  // a plain block: its local step left d(z) in `out`
    plain_damper_splits(blk.count(), len2, m_damper_axis4.data() + 4 * first,
                        m_damper_rate.data() + first, out + 3 * first, scale + first);
    return;
  }
  for_each_index(blk.count(), blk.count() >= kParallelSprings, m_threads, [&](int s) {
    const size_t k = first + s;
    Vec3 d(blk.offset.data() + 3 * s);
    for (int j = 0; j < blk.size; ++j)
      d += blk.weights[blk.size * s + j] * Vec3(z + 3 * blk.points[blk.size * s + j]);
    // q = e d - (a . d) a, a = sqrt(c/dt) n0: the isotropic damper's part across n0.
    const Vec3 a(m_damper_axis4.data() + 4 * k);
    Eigen::Map<Vec3> o(out + 3 * k);
    o = scale[k] * o + m_damper_rate[k] * d - a.dot(d) * a;
    scale[k] = 1;
  });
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
    f(static_cast<int>(static_cast<long>(count) * t / threads),
      static_cast<int>(static_cast<long>(count) * (t + 1) / threads));
}

// Spring s's d = b + sum w_k z_{p_k} (pts: byte offsets into z4, 4 per point, N per spring).
// `Offset`: b is loaded (surface springs have none); `Unit`: the weights are (1, -1) or
// (1, -1/2, -1/2) and are not loaded.
template <int N, bool Offset, bool Unit = false>
__attribute__((always_inline)) inline Lane4 stencil4(const int* pts, const double* w,
                                                     const double* b, const double* z4, int s) {
  Lane4 d;
  if constexpr (Unit && N == 2) {
    d = load4_at(z4, pts[2 * s]) - load4_at(z4, pts[2 * s + 1]);
  } else if constexpr (Unit && N == 3) {
    d = load4_at(z4, pts[3 * s]) -
        0.5 * (load4_at(z4, pts[3 * s + 1]) + load4_at(z4, pts[3 * s + 2]));
  } else {
    d = w[N * s] * load4_at(z4, pts[N * s]);
    for (int k = 1; k < N; ++k) d += w[N * s + k] * load4_at(z4, pts[N * s + k]);
  }
  if constexpr (Offset) d += Lane4{b[3 * s], b[3 * s + 1], b[3 * s + 2], 0.0};
  return d;
}

// c_s d_s for springs [begin, end) of stencil size N (the dampers' pull at the step's start, up
// to 1/dt), as stencils4.
template <int N, bool Offset>
MEDSPRING_SIMD_CLONES void damped_vectors4(const int* pts, const double* w, const double* b,
                                           const double* damping, const double* x4, int begin,
                                           int end, double* d4) {
  for (int s = begin; s < end; ++s) {
    const Lane4 d = stencil4<N, Offset>(pts, w, b, x4, s);
    store4(d4 + 4 * static_cast<size_t>(s), damping[s] * d);
  }
}

void damped_vectors(const SpringBlock& blk, const double* x4, int begin, int end, double* d4) {
  using Kernel = void (*)(const int*, const double*, const double*, const double*, const double*,
                          int, int, double*);
  static constexpr Kernel kKernels[2][3] = {
      {damped_vectors4<1, false>, damped_vectors4<2, false>, damped_vectors4<3, false>},
      {damped_vectors4<1, true>, damped_vectors4<2, true>, damped_vectors4<3, true>}};
  kKernels[blk.has_offsets][blk.size - 1](blk.point_bytes.data(), blk.weights.data(),
                                          blk.offset.data(), blk.damping.data(), x4, begin, end,
                                          d4);
}

// Clustered springs [begin, end) of stencil size N: d (4 per spring, as stencils4), and each
// cluster's F = sum k d d0^T by columns into F4 (3 Lane4 per cluster: column j is sum (k d0_j) d).
template <int N, bool Offset>
MEDSPRING_SIMD_CLONES void clustered_vectors4(const int* pts, const double* w, const double* b,
                                              const int* cluster, const double* kd0_4,
                                              const double* z4, int begin, int end, double* d4,
                                              double* F4) {
  for (int s = begin; s < end; ++s) {
    const Lane4 d = stencil4<N, Offset>(pts, w, b, z4, s);
    store4(d4 + 4 * static_cast<size_t>(s), d);
    const double* kd0 = kd0_4 + 4 * static_cast<size_t>(s);
    double* F = F4 + 12 * static_cast<size_t>(cluster[s]);
    for (int j = 0; j < 3; ++j) store4(F + 4 * j, load4(F + 4 * j) + kd0[j] * d);
  }
}

void clustered_vectors(const SpringBlock& blk, const double* z4, double* d4, double* F4) {
  using Kernel = void (*)(const int*, const double*, const double*, const int*, const double*,
                          const double*, int, int, double*, double*);
  static constexpr Kernel kKernels[2][3] = {
      {clustered_vectors4<1, false>, clustered_vectors4<2, false>, clustered_vectors4<3, false>},
      {clustered_vectors4<1, true>, clustered_vectors4<2, true>, clustered_vectors4<3, true>}};
  kKernels[blk.has_offsets][blk.size - 1](
      blk.point_bytes.data(), blk.weights.data(), blk.offset.data(), blk.cluster.data(),
      blk.stiff_rest_vector4.data(), z4, 0, blk.count(), d4, F4);
}

// Clustered springs' terms g = R (k d0) - (k + c/dt) d in place of d, R4 each cluster's rotation by
// columns (3 Lane4 per cluster); where `axis4` is given (dampers along the springs), less
// (a . d) a, with k + c/dt - e in stiffness_damped (SpringKernels::begin_along_spring_dampers).
MEDSPRING_SIMD_CLONES void clustered_terms4(const int* cluster, const double* kd0_4,
                                            const double* stiffness_damped, const double* R4,
                                            const double* axis4, int count, double* g4) {
  for (int s = 0; s < count; ++s) {
    const double* R = R4 + 12 * static_cast<size_t>(cluster[s]);
    const double* kd0 = kd0_4 + 4 * static_cast<size_t>(s);
    double* g = g4 + 4 * static_cast<size_t>(s);
    const Lane4 d = load4(g);
    Lane4 term =
        kd0[0] * load4(R) + kd0[1] * load4(R + 4) + kd0[2] * load4(R + 8) - stiffness_damped[s] * d;
    if (axis4) {
      const Lane4 a = load4(axis4 + 4 * static_cast<size_t>(s)), ad = a * d;
      term -= (ad[0] + ad[1] + ad[2]) * a;
    }
    store4(g, term);
  }
}

// 1/sqrt(l2) for four values at once: the single-precision estimate (12 bits; SSE, so every
// x86-64 has it) and two Newton steps (24 bits, then 48: a relative error near 1e-14, far
// below the iteration's own), several times cheaper than a square root and a division.
inline __attribute__((always_inline)) Lane4 inverse_sqrt4(Lane4 l2) {
#if defined(__x86_64__)
  typedef float Float4 __attribute__((vector_size(16)));
  const __m128 estimate =
      _mm_rsqrt_ps(reinterpret_cast<__m128>(__builtin_convertvector(l2, Float4)));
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

typedef long Mask4 __attribute__((vector_size(32)));

// The sums of lanes 0-2 of a, b, c and e, as one value (their fourth lanes are zero): two
// rounds of pairwise shuffles instead of twelve scalar extractions.
inline __attribute__((always_inline)) Lane4 lane_sums4(Lane4 a, Lane4 b, Lane4 c, Lane4 e) {
  const Lane4 ab = shuffle4<0, 4, 2, 6>(a, b) + shuffle4<1, 5, 3, 7>(a, b);  // a01 b01 a23 b23
  const Lane4 ce = shuffle4<0, 4, 2, 6>(c, e) + shuffle4<1, 5, 3, 7>(c, e);
  return shuffle4<0, 1, 4, 5>(ab, ce) + shuffle4<2, 3, 6, 7>(ab, ce);
}

// The residual's term of plain springs [begin, end) of stencil size N, four springs at a time
// in one pass: d = b + sum w_k z_{p_k}, then g = (k L/|d| - (k + c/dt)) d (4 per spring). A
// spring of no length has no direction: its projection is taken along x (k L e_x). `Offset`:
// the block has offsets b (surface springs have none). `Along`: the dampers act along the
// springs, g += q = e d - (a . d) a (axis4: a, 4 per spring; stiffness_damped then holds
// k + c/dt - e; see SpringKernels::begin_along_spring_dampers).
template <int N, bool Offset, bool Unit, bool Along>
MEDSPRING_SIMD_CLONES void plain_residuals4(const int* __restrict pts, const double* __restrict w,
                                            const double* __restrict b,
                                            const double* __restrict stiffness_rest,
                                            const double* __restrict stiffness_damped,
                                            const double* __restrict axis4,
                                            const double* __restrict z4, int begin, int end,
                                            double* __restrict g4) {
  const auto vector_of = [&](int s) __attribute__((always_inline)) {
    return stencil4<N, Offset, Unit>(pts, w, b, z4, s);
  };
  const Lane4 one = {1, 1, 1, 1}, tiny = {1e-24, 1e-24, 1e-24, 1e-24};
  // Springs s0 .. s0 + count - 1 (count <= 4; a short group repeats its last spring): their
  // vectors into d and squared lengths into l2.
  const auto vectors = [&](int s0, int count, Lane4* d, Lane4& l2) __attribute__((always_inline)) {
    for (int j = 0; j < 4; ++j) d[j] = vector_of(s0 + (j < count ? j : count - 1));
    l2 = lane_sums4(d[0] * d[0], d[1] * d[1], d[2] * d[2], d[3] * d[3]);
  };
  // Their terms from d and l2.
  const auto terms = [&](int s0, int count, const Lane4* d, Lane4 l2)
      __attribute__((always_inline)) {
    Lane4 kl, kc;
    if (count == 4) {
      kl = load4(stiffness_rest + s0);
      kc = load4(stiffness_damped + s0);
    } else {
      for (int j = 0; j < 4; ++j) {
        kl[j] = stiffness_rest[s0 + (j < count ? j : count - 1)];
        kc[j] = stiffness_damped[s0 + (j < count ? j : count - 1)];
      }
    }
    const Mask4 ok = l2 > tiny;
    const Lane4 safe = reinterpret_cast<Lane4>((reinterpret_cast<Mask4>(l2) & ok) |
                                               (reinterpret_cast<Mask4>(one) & ~ok));
    const Lane4 scale =
        reinterpret_cast<Lane4>(reinterpret_cast<Mask4>(kl * inverse_sqrt4(safe)) & ok) - kc;
    [[maybe_unused]] Lane4 a[4], dots = {0, 0, 0, 0};
    if constexpr (Along) {
      for (int j = 0; j < 4; ++j)
        a[j] = load4(axis4 + 4 * static_cast<size_t>(s0 + (j < count ? j : count - 1)));
      dots = lane_sums4(a[0] * d[0], a[1] * d[1], a[2] * d[2], a[3] * d[3]);
    }
    for (int j = 0; j < count; ++j) {
      Lane4 g = scale[j] * d[j];
      if constexpr (Along) g -= dots[j] * a[j];
      if (__builtin_expect(!ok[j], 0)) g[0] += kl[j];
      store4(g4 + 4 * static_cast<size_t>(s0 + j), g);
    }
  };
  // Software-pipelined: the next group's loads and lengths are issued before this group's
  // inverse square roots, whose chain of dependent operations would otherwise stall the loop.
  int s0 = begin;
  if (end - s0 >= 4) {
    Lane4 d[4], l2;
    vectors(s0, 4, d, l2);
    for (; s0 + 8 <= end; s0 += 4) {
      Lane4 d_next[4], l2_next;
      vectors(s0 + 4, 4, d_next, l2_next);
      terms(s0, 4, d, l2);
      for (int j = 0; j < 4; ++j) d[j] = d_next[j];
      l2 = l2_next;
    }
    terms(s0, 4, d, l2);
    s0 += 4;
  }
  if (s0 < end) {
    Lane4 d[4], l2;
    vectors(s0, end - s0, d, l2);
    terms(s0, end - s0, d, l2);
  }
}

// The residual's terms of plain springs [begin, end) of `blk`; axis4 (the dampers along the
// springs, or null) starts at the block's first spring.
void plain_residuals(const SpringBlock& blk, const double* stiffness_damped, const double* axis4,
                     const double* z4, int begin, int end, double* g4) {
  using Kernel = void (*)(const int*, const double*, const double*, const double*, const double*,
                          const double*, const double*, int, int, double*);
  static constexpr Kernel kKernels[2][2][2][3] = {
      {{{plain_residuals4<1, false, false, false>, plain_residuals4<2, false, false, false>,
         plain_residuals4<3, false, false, false>},
        {plain_residuals4<1, false, false, false>, plain_residuals4<2, false, true, false>,
         plain_residuals4<3, false, true, false>}},
       {{plain_residuals4<1, true, false, false>, plain_residuals4<2, true, false, false>,
         plain_residuals4<3, true, false, false>},
        {plain_residuals4<1, true, false, false>, plain_residuals4<2, true, true, false>,
         plain_residuals4<3, true, true, false>}}},
      {{{plain_residuals4<1, false, false, true>, plain_residuals4<2, false, false, true>,
         plain_residuals4<3, false, false, true>},
        {plain_residuals4<1, false, false, true>, plain_residuals4<2, false, true, true>,
         plain_residuals4<3, false, true, true>}},
       {{plain_residuals4<1, true, false, true>, plain_residuals4<2, true, false, true>,
         plain_residuals4<3, true, false, true>},
        {plain_residuals4<1, true, false, true>, plain_residuals4<2, true, true, true>,
         plain_residuals4<3, true, true, true>}}}};
  kKernels[axis4 != nullptr][blk.has_offsets][blk.unit_weights][blk.size - 1](
      blk.point_bytes.data(), blk.weights.data(), blk.offset.data(), blk.stiffness_rest.data(),
      stiffness_damped, axis4, z4, begin, end, g4);
}

// out_i = sum over point i's incidences of w g_s, for points [begin, end).
MEDSPRING_SIMD_CLONES void gather_rows4(IncidenceView incidence, const double* g4, int begin,
                                        int end, double* out4) {
  for (int i = begin; i < end; ++i)
    store4(out4 + 4 * static_cast<size_t>(i), gather_row4(incidence, g4, i));
}

// out_i += scale sum over point i's incidences of w g_s, for points [begin, end).
MEDSPRING_SIMD_CLONES void add_gathered_rows4(IncidenceView incidence, const double* g4,
                                              double scale, int begin, int end, double* out4) {
  for (int i = begin; i < end; ++i) {
    double* out = out4 + 4 * static_cast<size_t>(i);
    store4(out, load4(out) + scale * gather_row4(incidence, g4, i));
  }
}

}  // namespace

namespace {

// Dampers along springs [begin, end) of stencil size N: from d = d(x) (as stencil4), a =
// sqrt(c/dt) d/|d| (4 per spring) and e = c/dt, both zero where d has no length (no direction:
// the damper stays isotropic) or there is no damper, and the residual's k + c/dt - e.
template <int N, bool Offset>
MEDSPRING_SIMD_CLONES void damper_axes4(const int* pts, const double* w, const double* b,
                                        const double* stiffness, const double* damping,
                                        double inv_dt, const double* x4, int begin, int end,
                                        double* axis4, double* rate, double* stiffness_damped) {
  for (int s = begin; s < end; ++s) {
    const Lane4 d = stencil4<N, Offset>(pts, w, b, x4, s), d2 = d * d;
    const double len2 = d2[0] + d2[1] + d2[2], r = damping[s] * inv_dt;
    const bool along = r > 0 && len2 > 1e-24;
    store4(axis4 + 4 * static_cast<size_t>(s), (along ? std::sqrt(r / len2) : 0.0) * d);
    rate[s] = along ? r : 0.0;
    stiffness_damped[s] = along ? stiffness[s] : stiffness[s] + r;
  }
}

// The same from each spring's c d(x) (damped4, 4 per spring, as damped_vectors4 leaves it),
// for springs [begin, end) of a block: a = sqrt(c/dt) cd/|cd|.
MEDSPRING_SIMD_CLONES void damper_axes_of_damped4(const double* damped4, const double* stiffness,
                                                  const double* damping, double inv_dt, int begin,
                                                  int end, double* axis4, double* rate,
                                                  double* stiffness_damped) {
  for (int s = begin; s < end; ++s) {
    const Lane4 cd = load4(damped4 + 4 * static_cast<size_t>(s)), cd2 = cd * cd;
    const double c = damping[s], r = c * inv_dt, len2 = cd2[0] + cd2[1] + cd2[2];
    const bool along = r > 0 && len2 > 1e-24 * c * c;  // |d|^2 > 1e-24, as damper_axes4
    store4(axis4 + 4 * static_cast<size_t>(s), (along ? std::sqrt(r / len2) : 0.0) * cd);
    rate[s] = along ? r : 0.0;
    stiffness_damped[s] = along ? stiffness[s] : stiffness[s] + r;
  }
}

// base_i += (1/dt) (sum_j C_ij x_j + offset_i) for points [begin, end): the dampers' pull at
// the step's start (C by rows, as SpringKernels::DamperRows), two sums per point.
MEDSPRING_SIMD_CLONES void add_damper_rows4(const int* start, const int* column_bytes,
                                            const double* value, const double* offset4,
                                            const double* x4, double inv_dt, int begin, int end,
                                            double* base4) {
  for (int i = begin; i < end; ++i) {
    Lane4 a = load4(offset4 + 4 * static_cast<size_t>(i)), b = {0, 0, 0, 0};
    int e = start[i];
    for (; e + 1 < start[i + 1]; e += 2) {
      a += value[e] * load4_at(x4, column_bytes[e]);
      b += value[e + 1] * load4_at(x4, column_bytes[e + 1]);
    }
    if (e < start[i + 1]) a += value[e] * load4_at(x4, column_bytes[e]);
    double* out = base4 + 4 * static_cast<size_t>(i);
    store4(out, load4(out) + inv_dt * (a + b));
  }
}

}  // namespace

void SpringKernels::begin_along_spring_dampers(const double* x4, double inv_dt) {
  if (!m_along) return;
  using Kernel = void (*)(const int*, const double*, const double*, const double*, const double*,
                          double, const double*, int, int, double*, double*, double*);
  static constexpr Kernel kKernels[2][3] = {
      {damper_axes4<1, false>, damper_axes4<2, false>, damper_axes4<3, false>},
      {damper_axes4<1, true>, damper_axes4<2, true>, damper_axes4<3, true>}};
  const int n = static_cast<int>(m_incidence.start.size()) - 1;
  for (size_t b = 0; b < m_blocks.size(); ++b) {
    const SpringBlock& blk = m_blocks[b];
    const size_t first = m_block_start[b];
    for_each_range(blk.count(), n >= kParallelResidualPoints, m_threads, [&](int begin, int end) {
      kKernels[blk.has_offsets][blk.size - 1](
          blk.point_bytes.data(), blk.weights.data(), blk.offset.data(), blk.stiffness.data(),
          blk.damping.data(), inv_dt, x4, begin, end, m_damper_axis4.data() + 4 * first,
          m_damper_rate.data() + first, m_stiffness_damped_along.data() + first);
    });
  }
}

void SpringKernels::begin_residual_step(const double* x4, double inv_dt, double* base4) {
  if (inv_dt != m_stiffness_damped_inv_dt) {
    m_stiffness_damped_inv_dt = inv_dt;
    for (size_t b = 0; b < m_blocks.size(); ++b) {
      const SpringBlock& blk = m_blocks[b];
      double* kc = m_stiffness_damped.data() + m_block_start[b];
      for (int s = 0; s < blk.count(); ++s) kc[s] = blk.stiffness[s] + blk.damping[s] * inv_dt;
    }
  }
  if (!m_has_dampers) return;
  const int n = static_cast<int>(m_incidence.start.size()) - 1;
  const bool parallel = n >= kParallelResidualPoints;
  if (!m_along) {
    for_each_range(n, parallel, m_threads, [&](int begin, int end) {
      add_damper_rows4(m_damper_rows.start.data(), m_damper_rows.column_bytes.data(),
                       m_damper_rows.value.data(), m_damper_rows.offset4.data(), x4, inv_dt, begin,
                       end, base4);
    });
    return;
  }
  // sum w (c/dt) d(x): the dampers pull d(z) back toward the spring's vector at the step's
  // start. It is the same in every iteration, so it joins the per-point part once.
  for (size_t b = 0; b < m_blocks.size(); ++b) {
    const SpringBlock& blk = m_blocks[b];
    double* out = m_buffer4.data() + 4 * static_cast<size_t>(m_block_start[b]);
    for_each_range(blk.count(), parallel, m_threads,
                   [&](int begin, int end) { damped_vectors(blk, x4, begin, end, out); });
  }
  for_each_range(n, parallel, m_threads, [&](int begin, int end) {
    add_gathered_rows4(incidence(), m_buffer4.data(), inv_dt, begin, end, base4);
  });
  if (!m_along) return;
  // The dampers' directions from the same c d(x) (begin_along_spring_dampers' work, without
  // its stencils).
  for (size_t b = 0; b < m_blocks.size(); ++b) {
    const SpringBlock& blk = m_blocks[b];
    const size_t first = m_block_start[b];
    for_each_range(blk.count(), parallel, m_threads, [&](int begin, int end) {
      damper_axes_of_damped4(m_buffer4.data() + 4 * first, blk.stiffness.data(), blk.damping.data(),
                             inv_dt, begin, end, m_damper_axis4.data() + 4 * first,
                             m_damper_rate.data() + first, m_stiffness_damped_along.data() + first);
    });
  }
}

void SpringKernels::residual(const double* z4, double* out4, bool refine) {
  spring_terms(z4, refine);
  const int n = static_cast<int>(m_incidence.start.size()) - 1;
  for_each_range(n, n >= kParallelResidualPoints, m_threads, [&](int begin, int end) {
    gather_rows4(incidence(), m_buffer4.data(), begin, end, out4);
  });
}

void SpringKernels::spring_terms(const double* z4, bool refine) {
  const int n = static_cast<int>(m_incidence.start.size()) - 1;
  for (int b = 0; b < 3; ++b) {
    const SpringBlock& blk = m_blocks[b];
    if (blk.count() == 0) continue;
    const size_t first = m_block_start[b];
    double* g4 = m_buffer4.data() + 4 * first;
    const double* axis4 = m_along ? m_damper_axis4.data() + 4 * first : nullptr;
    const double* kc = (m_along ? m_stiffness_damped_along : m_stiffness_damped).data() + first;
    for_each_range(blk.count(), n >= kParallelResidualPoints, m_threads, [&](int begin, int end) {
      plain_residuals(blk, kc, axis4, z4, begin, end, g4);
    });
  }
  if (!m_rotation.empty()) {
    // Clustered springs: their vectors d first, which give the clusters' F = sum k d d0^T and so
    // their rotations, then g = k R d0 - (k + c/dt) d. (One thread: the clusters' sums are shared.)
    std::fill(m_cluster4.begin(), m_cluster4.end(), 0.0);
    for (int b = 3; b < 6; ++b)
      clustered_vectors(m_blocks[b], z4,
                        m_buffer4.data() + 4 * static_cast<size_t>(m_block_start[b]),
                        m_cluster4.data());
    for (size_t f = 0; f < m_cluster_matrix.size(); ++f)
      for (int j = 0; j < 3; ++j)
        for (int a = 0; a < 3; ++a) m_cluster_matrix[f](a, j) = m_cluster4[12 * f + 4 * j + a];
    solve_rotations(refine);
    for (size_t f = 0; f < m_rotation.size(); ++f)
      for (int j = 0; j < 3; ++j)
        for (int a = 0; a < 3; ++a) m_rotation4[12 * f + 4 * j + a] = m_rotation[f](a, j);
    for (int b = 3; b < 6; ++b) {
      const SpringBlock& blk = m_blocks[b];
      const size_t first = m_block_start[b];
      clustered_terms4(blk.cluster.data(), blk.stiff_rest_vector4.data(),
                       (m_along ? m_stiffness_damped_along : m_stiffness_damped).data() + first,
                       m_rotation4.data(), m_along ? m_damper_axis4.data() + 4 * first : nullptr,
                       blk.count(), m_buffer4.data() + 4 * first);
    }
  }
}

}  // namespace medspring
