#include "solve/spring_kernels.hpp"

#include <cmath>

namespace medspring {

SpringKernels::SpringKernels(const SpringModel& model, bool only_projected) {
  m_blocks.resize(3);
  for (int b = 0; b < 3; ++b) m_blocks[b].size = b + 1;
  for (size_t s = 0; s < model.springs.size(); ++s) {
    const Spring& sp = model.springs[s];
    if (only_projected && sp.rest <= 0) continue;
    SpringBlock& blk = m_blocks[sp.count - 1];
    blk.model_index.push_back(static_cast<int>(s));
    for (int k = 0; k < sp.count; ++k) {
      blk.points.push_back(sp.points[k]);
      blk.weights.push_back(sp.weights[k]);
    }
    blk.offset.insert(blk.offset.end(), {sp.offset.x(), sp.offset.y(), sp.offset.z()});
    blk.rest.push_back(sp.rest);
    blk.stiffness.push_back(sp.stiffness);
    blk.damping.push_back(sp.damping);
  }
  const int n = model.num_points();
  std::vector<int> count(n + 1, 0);
  for (const SpringBlock& blk : m_blocks)
    for (int p : blk.points) ++count[p + 1];
  m_incidence.start.assign(n + 1, 0);
  for (int i = 0; i < n; ++i) m_incidence.start[i + 1] = m_incidence.start[i] + count[i + 1];
  const int total = m_incidence.start[n];
  m_incidence.offset.resize(total);
  m_incidence.weight.resize(total);
  m_block_start.assign(4, 0);
  for (int b = 0; b < 3; ++b) m_block_start[b + 1] = m_block_start[b] + m_blocks[b].count();
  std::vector<int> fill(m_incidence.start.begin(), m_incidence.start.end() - 1);
  for (int b = 0; b < 3; ++b) {
    const SpringBlock& blk = m_blocks[b];
    for (int s = 0; s < blk.count(); ++s)
      for (int k = 0; k < blk.size; ++k) {
        const int p = blk.points[s * blk.size + k];
        const int at = fill[p]++;
        m_incidence.offset[at] = 3 * (m_block_start[b] + s);
        m_incidence.weight[at] = blk.weights[s * blk.size + k];
      }
  }
  m_buffer.assign(3 * static_cast<size_t>(m_block_start[3]), 0.0);
}

void SpringKernels::gather(const double* per_spring, double* out) const {
  const int n = static_cast<int>(m_incidence.start.size()) - 1;
#pragma omp parallel for schedule(static) num_threads(m_threads) if (m_threads > 1)
  for (int i = 0; i < n; ++i) {
    double ax = 0, ay = 0, az = 0;
    for (int e = m_incidence.start[i]; e < m_incidence.start[i + 1]; ++e) {
      const double w = m_incidence.weight[e];
      const double* q = per_spring + m_incidence.offset[e];
      ax += w * q[0];
      ay += w * q[1];
      az += w * q[2];
    }
    out[3 * i] += ax;
    out[3 * i + 1] += ay;
    out[3 * i + 2] += az;
  }
}

namespace {

// d = sum w_k x_{p_k} (+ b when `with_offset`) for spring s of a block: positions give the
// spring's vector, velocities its rate of change.
inline void stencil(const SpringBlock& blk, int s, const double* x, double d[3], bool with_offset = true) {
  const double* b = &blk.offset[3 * s];
  d[0] = with_offset ? b[0] : 0.0;
  d[1] = with_offset ? b[1] : 0.0;
  d[2] = with_offset ? b[2] : 0.0;
  for (int k = 0; k < blk.size; ++k) {
    const double w = blk.weights[s * blk.size + k];
    const double* p = x + 3 * blk.points[s * blk.size + k];
    d[0] += w * p[0];
    d[1] += w * p[1];
    d[2] += w * p[2];
  }
}

}  // namespace

void SpringKernels::add_forces(const double* x, const double* v, DamperMode mode, double* f) {
  for (int b = 0; b < 3; ++b) {
    const SpringBlock& blk = m_blocks[b];
    double* out = m_buffer.data() + 3 * m_block_start[b];
#pragma omp parallel for schedule(static) num_threads(m_threads) if (m_threads > 1)
    for (int s = 0; s < blk.count(); ++s) {
      double d[3];
      stencil(blk, s, x, d);
      const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      const double L = blk.rest[s], k = blk.stiffness[s];
      // Force on the stencil vector: -k (|d| - L) d/|d| (zero-length: -k d).
      double scale = L == 0 ? -k : (len > 1e-12 ? -k * (len - L) / len : 0.0);
      double g[3] = {scale * d[0], scale * d[1], scale * d[2]};
      const double c = blk.damping[s];
      if (c > 0 && v) {
        double dv[3];
        stencil(blk, s, v, dv, false);
        if (mode == DamperMode::Isotropic || len <= 1e-12) {
          g[0] -= c * dv[0];
          g[1] -= c * dv[1];
          g[2] -= c * dv[2];
        } else {
          const double rate = (d[0] * dv[0] + d[1] * dv[1] + d[2] * dv[2]) / (len * len);
          g[0] -= c * rate * d[0];
          g[1] -= c * rate * d[1];
          g[2] -= c * rate * d[2];
        }
      }
      out[3 * s] = g[0];
      out[3 * s + 1] = g[1];
      out[3 * s + 2] = g[2];
    }
  }
  gather(m_buffer.data(), f);
}

void SpringKernels::add_projections(const double* z, double* rhs) {
  for (int b = 0; b < 3; ++b) {
    const SpringBlock& blk = m_blocks[b];
    double* out = m_buffer.data() + 3 * m_block_start[b];
#pragma omp parallel for schedule(static) num_threads(m_threads) if (m_threads > 1)
    for (int s = 0; s < blk.count(); ++s) {
      double d[3];
      stencil(blk, s, z, d);
      const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      const double L = blk.rest[s], k = blk.stiffness[s];
      const double* o = &blk.offset[3 * s];
      double p[3];
      if (len > 1e-12) {
        const double r = L / len;
        p[0] = r * d[0];
        p[1] = r * d[1];
        p[2] = r * d[2];
      } else {
        p[0] = L;
        p[1] = p[2] = 0;
      }
      out[3 * s] = k * (p[0] - o[0]);
      out[3 * s + 1] = k * (p[1] - o[1]);
      out[3 * s + 2] = k * (p[2] - o[2]);
    }
  }
  gather(m_buffer.data(), rhs);
}

}  // namespace medspring
