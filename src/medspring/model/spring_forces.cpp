#include "medspring/model/spring_forces.hpp"

#include <array>
#include <cmath>

#include "medspring/model/cluster_rotation.hpp"

namespace medspring {

namespace {

constexpr double kTiny = 1e-12;

// Unit direction of d, or a fixed axis when d vanishes (a zero-length spring at rest has no
// direction; any choice gives zero force there).
Vec3 direction(const Vec3& d, double len) {
  return len > kTiny ? Vec3(d / len) : Vec3::UnitX();
}

// Rate of change of |d| direction projector for the damper of spring s at x.
Mat3 damper_block(const Spring& s, const Vec3& d, DamperMode mode) {
  if (mode == DamperMode::Isotropic) return s.damping * Mat3::Identity();
  const double len = d.norm();
  if (len <= kTiny) return s.damping * Mat3::Identity();
  const Vec3 u = d / len;
  return s.damping * u * u.transpose();
}

void add_blocks(std::vector<Eigen::Triplet<double>>& t, const Spring& s, const Mat3& H) {
  for (int a = 0; a < s.count; ++a)
    for (int b = 0; b < s.count; ++b) {
      const double w = s.weights[a] * s.weights[b];
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
          if (H(r, c) != 0) t.emplace_back(3 * s.points[a] + r, 3 * s.points[b] + c, w * H(r, c));
    }
}

// The faces' enclosed volume is V = sum over faces of (x0 - o) . ((x1 - o) x (x2 - o)) / 6 for
// any fixed o; o at a rest point keeps the terms the organ's size, not its distance from the
// image's origin, whose cancellation cost digits.
Vec3 volume_origin(const SpringModel& m) {
  return m.rest_positions.head<3>();
}

// g += scale dV/dx; returns V.
double add_volume_gradient(const SpringModel& m, const Eigen::VectorXd& x, double scale,
                           Eigen::VectorXd& g) {
  const Vec3 o = volume_origin(m);
  double v = 0;
  for (const Face& f : m.surface_faces) {
    const Vec3 a = x.segment<3>(3 * f[0]) - o, b = x.segment<3>(3 * f[1]) - o,
               c = x.segment<3>(3 * f[2]) - o;
    const Vec3 bc = b.cross(c);
    v += a.dot(bc);
    g.segment<3>(3 * f[0]) += scale / 6 * bc;
    g.segment<3>(3 * f[1]) += scale / 6 * c.cross(a);
    g.segment<3>(3 * f[2]) += scale / 6 * a.cross(b);
  }
  return v / 6;
}

Mat3 cross_matrix(const Vec3& v) {
  Mat3 m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

}  // namespace

double enclosed_volume(const SpringModel& m, const Eigen::VectorXd& x) {
  if (m.surface_faces.empty()) return 0;
  const Vec3 o = volume_origin(m);
  double v = 0;
  for (const Face& f : m.surface_faces)
    v += (x.segment<3>(3 * f[0]) - o)
             .dot((x.segment<3>(3 * f[1]) - o).cross(x.segment<3>(3 * f[2]) - o));
  return v / 6;
}

double volume_energy(const SpringModel& m, const Eigen::VectorXd& x) {
  if (!(m.volume_modulus > 0)) return 0;
  const double dv = enclosed_volume(m, x) - m.rest_volume;
  return 0.5 * m.volume_modulus * dv * dv / m.rest_volume;
}

void add_volume_forces(const SpringModel& m, const Eigen::VectorXd& x, Eigen::VectorXd& f) {
  if (m.volume_modulus > 0)
    add_volume_gradient(
        m, x, -m.volume_modulus * (enclosed_volume(m, x) - m.rest_volume) / m.rest_volume, f);
}

double volume_rank_one(const SpringModel& m, const Eigen::VectorXd& x, Eigen::VectorXd& u,
                       double* volume) {
  u.setZero(x.size());
  if (!(m.volume_modulus > 0)) return 0;
  const double v = add_volume_gradient(m, x, 1.0, u);
  if (volume) *volume = v;
  return m.volume_modulus / m.rest_volume;
}

double spring_energy(const Vec3& d, double rest, double k) {
  const double e = d.norm() - rest;
  return 0.5 * k * e * e;
}

Vec3 spring_gradient(const Vec3& d, double rest, double k) {
  const double len = d.norm();
  if (rest == 0) return k * d;  // zero rest length: linear, defined everywhere
  return k * (len - rest) * direction(d, len);
}

Mat3 spring_hessian(const Vec3& d, double rest, double k, bool project) {
  if (rest == 0) return k * Mat3::Identity();
  const double len = d.norm();
  const Vec3 u = direction(d, len);
  const Mat3 P = u * u.transpose();
  double transverse = len > kTiny ? 1.0 - rest / len : 0.0;
  if (project && transverse < 0) transverse = 0;
  return k * (P + transverse * (Mat3::Identity() - P));
}

double elastic_energy(const SpringModel& m, const Eigen::VectorXd& x) {
  const std::vector<Mat3> R = cluster_rotations(m, x);
  double e = 0;
  for (const Spring& s : m.springs)
    e += s.cluster >= 0
             ? 0.5 * s.stiffness * (s.vector(x) - R[s.cluster] * s.rest_vector).squaredNorm()
             : spring_energy(s.vector(x), s.rest, s.stiffness);
  return e + volume_energy(m, x);
}

void add_elastic_forces(const SpringModel& m, const Eigen::VectorXd& x, Eigen::VectorXd& f) {
  const std::vector<Mat3> R = cluster_rotations(m, x);
  for (const Spring& s : m.springs) {
    const Vec3 g = s.cluster >= 0 ? Vec3(s.stiffness * (s.vector(x) - R[s.cluster] * s.rest_vector))
                                  : spring_gradient(s.vector(x), s.rest, s.stiffness);
    for (int k = 0; k < s.count; ++k) f.segment<3>(3 * s.points[k]) -= s.weights[k] * g;
  }
  add_volume_forces(m, x, f);
}

void add_damping_forces(const SpringModel& m, const Eigen::VectorXd& x, const Eigen::VectorXd& v,
                        Eigen::VectorXd& f) {
  for (const Spring& s : m.springs) {
    if (s.damping == 0) continue;
    Vec3 dv = Vec3::Zero();
    for (int k = 0; k < s.count; ++k) dv += s.weights[k] * v.segment<3>(3 * s.points[k]);
    const Vec3 fd = damper_block(s, s.vector(x), m.damper_mode) * dv;
    for (int k = 0; k < s.count; ++k) f.segment<3>(3 * s.points[k]) -= s.weights[k] * fd;
  }
  for (int i = 0; i < m.num_points(); ++i)
    f.segment<3>(3 * i) -= m.point_damping[i] * v.segment<3>(3 * i);
}

Eigen::SparseMatrix<double> cluster_coupling(const SpringModel& m, const Eigen::VectorXd& x,
                                             Eigen::VectorXd& coef) {
  // E = sum 1/2 k (|d|^2 + |d0|^2) - max_R tr(R^T F) at the best R, with F linear in x: the
  // coupling is minus the curvature of that maximum (rotation_curvature) along dF = sum k dd d0^T.
  const std::vector<Mat3> F = cluster_matrices(m, x);
  std::vector<RotationCurvature> c(m.clusters);
  coef.resize(3 * m.clusters);
  for (int f = 0; f < m.clusters; ++f) {
    c[f] = rotation_curvature(F[f]);
    coef.segment<3>(3 * f) = -c[f].weight;
  }
  std::vector<Eigen::Triplet<double>> t;
  for (const Spring& s : m.springs) {
    if (s.cluster < 0) continue;
    const RotationCurvature& rc = c[s.cluster];
    for (int p = 0; p < 3; ++p) {
      const int i = RotationCurvature::kPairs[p][0], j = RotationCurvature::kPairs[p][1];
      const Vec3 z = s.stiffness * (rc.U.col(i) * s.rest_vector.dot(rc.V.col(j)) -
                                    rc.U.col(j) * s.rest_vector.dot(rc.V.col(i)));
      for (int a = 0; a < s.count; ++a)
        for (int r = 0; r < 3; ++r)
          t.emplace_back(3 * s.points[a] + r, 3 * s.cluster + p, s.weights[a] * z[r]);
    }
  }
  Eigen::SparseMatrix<double> q(3 * m.num_points(), 3 * m.clusters);
  q.setFromTriplets(t.begin(), t.end());
  return q;
}

Eigen::SparseMatrix<double> stiffness_matrix(const SpringModel& m, const Eigen::VectorXd& x,
                                             bool project, bool with_cluster_coupling) {
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(m.springs.size() * 27);
  for (const Spring& s : m.springs)
    add_blocks(t, s,
               s.cluster >= 0 ? Mat3(s.stiffness * Mat3::Identity())
                              : spring_hessian(s.vector(x), s.rest, s.stiffness, project));
  if (!project && m.volume_modulus > 0) {
    // The pressure's part, K (V - V0) / V0 d2V/dx2: per face, with (a, b, c) in its cyclic
    // order, dV/dx_b = (x_c - o) x (x_a - o) / 6, so block (b, a) is [x_c - o]x / 6 and block
    // (a, b) its transpose.
    const Vec3 o = volume_origin(m);
    const double p = m.volume_modulus * (enclosed_volume(m, x) - m.rest_volume) / m.rest_volume / 6;
    for (const Face& f : m.surface_faces)
      for (int k = 0; k < 3; ++k) {
        const int a = f[k], b = f[(k + 1) % 3], c = f[(k + 2) % 3];
        const Mat3 h = p * cross_matrix(x.segment<3>(3 * c) - o);  // d(dV/dx_b)/dx_a
        for (int r = 0; r < 3; ++r)
          for (int q = 0; q < 3; ++q) {
            t.emplace_back(3 * b + r, 3 * a + q, h(r, q));
            t.emplace_back(3 * a + q, 3 * b + r, h(r, q));
          }
      }
  }
  Eigen::SparseMatrix<double> K(3 * m.num_points(), 3 * m.num_points());
  K.setFromTriplets(t.begin(), t.end());
  if (!project && with_cluster_coupling && m.clusters > 0) {
    Eigen::VectorXd coef;
    const Eigen::SparseMatrix<double> q = cluster_coupling(m, x, coef);
    K += Eigen::SparseMatrix<double>(q * coef.asDiagonal() * q.transpose());
  }
  return K;
}

Eigen::SparseMatrix<double> damping_matrix(const SpringModel& m, const Eigen::VectorXd& x) {
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(m.springs.size() * 27 + 3 * m.num_points());
  for (const Spring& s : m.springs)
    if (s.damping > 0) add_blocks(t, s, damper_block(s, s.vector(x), m.damper_mode));
  for (int i = 0; i < m.num_points(); ++i)
    for (int r = 0; r < 3; ++r) t.emplace_back(3 * i + r, 3 * i + r, m.point_damping[i]);
  Eigen::SparseMatrix<double> D(3 * m.num_points(), 3 * m.num_points());
  D.setFromTriplets(t.begin(), t.end());
  return D;
}

double kinetic_energy(const SpringModel& m, const Eigen::VectorXd& v) {
  double e = 0;
  for (int i = 0; i < m.num_points(); ++i) e += 0.5 * m.mass[i] * v.segment<3>(3 * i).squaredNorm();
  return e;
}

}  // namespace medspring
