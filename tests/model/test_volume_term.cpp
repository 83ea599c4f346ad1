// The volume term of a spring model, K/2 (V - V0)^2 / V0 over the volume its surface faces
// enclose: the volume against analytic polyhedra and spheres, its forces and exact Hessian
// (sparse pressure part plus rank-one part) against finite differences, the pressure under a
// uniform scaling, invariance under rigid motions, no net force or torque, validation and the
// model file.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "expect_input_error.hpp"
#include "medspring/core/error.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/model/model_io.hpp"
#include "medspring/model/spring_forces.hpp"
#include "medspring/model/surface_model.hpp"
#include "model/finite_differences.hpp"
#include "test_support.hpp"

using namespace medspring;
using medspring::test::expect_input_error;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kBulk = 2e4;  // Pa: K / V0 u u^T is then comparable with the springs' stiffness
const Vec3 kCentreMm(10.0, -20.0, 5.0);  // off the origin: the volume must not depend on it

// An icosphere surface model (radius in mm, built in metres) with a volume term of modulus K.
SpringModel sphere_model(int level, double radius_mm, double modulus = kBulk, bool springs = true) {
  SpringModel m = build_surface_model(make_icosphere(level, radius_mm, kCentreMm));
  if (!springs) m.springs.clear();
  set_volume_modulus(m, modulus);
  return m;
}

Vec3 centre_m() {
  return 1e-3 * kCentreMm;
}

// Positions scaled by (sx, sy, sz) about the model's centre, plus Gaussian jitter (m).
Eigen::VectorXd deformed(const SpringModel& m, const Vec3& scale, double jitter,
                         std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, jitter);
  Eigen::VectorXd x = m.rest_positions;
  const Vec3 c = centre_m();
  for (int i = 0; i < m.num_points(); ++i) {
    const Vec3 p = x.segment<3>(3 * i) - c;
    x.segment<3>(3 * i) = c + scale.cwiseProduct(p) + Vec3(n(rng), n(rng), n(rng));
  }
  return x;
}

Eigen::VectorXd forces(const SpringModel& m, const Eigen::VectorXd& x) {
  Eigen::VectorXd f = Eigen::VectorXd::Zero(x.size());
  add_elastic_forces(m, x, f);
  return f;
}

// The volume term's part of the energy, forces: the model less the one without the term.
SpringModel without_volume(SpringModel m) {
  set_volume_modulus(m, 0);
  return m;
}

// Volume of a closed triangulated surface as tetrahedra from an inside point o (not the
// origin the model's formula uses).
double tetra_volume(const SpringModel& m, const Eigen::VectorXd& x, const Vec3& o) {
  double v = 0;
  for (const Face& f : m.surface_faces) {
    const Vec3 a = x.segment<3>(3 * f[0]) - o, b = x.segment<3>(3 * f[1]) - o,
               c = x.segment<3>(3 * f[2]) - o;
    v += a.dot(b.cross(c)) / 6;
  }
  return v;
}

// A hand-built box model: 8 corners, 12 outward triangles, no springs.
SpringModel box_model(const Vec3& lo, const Vec3& size) {
  SpringModel m;
  m.rest_positions.resize(24);
  for (int i = 0; i < 8; ++i)
    m.rest_positions.segment<3>(3 * i) =
        lo + Vec3((i & 1) ? size.x() : 0, (i & 2) ? size.y() : 0, (i & 4) ? size.z() : 0);
  m.mass = Eigen::VectorXd::Constant(8, 1e-3);
  m.point_damping = Eigen::VectorXd::Zero(8);
  m.surface_points = 8;
  // Corner index = x + 2 y + 4 z; each face's quad split in two, counter-clockwise from outside.
  m.surface_faces = {{0, 2, 3}, {0, 3, 1},   // z = 0, normal -z
                     {4, 5, 7}, {4, 7, 6},   // z = 1, normal +z
                     {0, 1, 5}, {0, 5, 4},   // y = 0, normal -y
                     {2, 6, 7}, {2, 7, 3},   // y = 1, normal +y
                     {0, 4, 6}, {0, 6, 2},   // x = 0, normal -x
                     {1, 3, 7}, {1, 7, 5}};  // x = 1, normal +x
  return m;
}

Mat3 rotation(double angle, Vec3 axis) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

}  // namespace

TEST(VolumeTerm, BoxVolumeIsExact) {
  const SpringModel box = box_model(Vec3(0.3, -0.2, 0.1), Vec3(0.02, 0.03, 0.05));
  EXPECT_NEAR(enclosed_volume(box, box.rest_positions), 0.02 * 0.03 * 0.05, 1e-18);
  SpringModel flipped = box;
  for (Face& f : flipped.surface_faces) std::swap(f[1], f[2]);
  EXPECT_NEAR(enclosed_volume(flipped, box.rest_positions), -0.02 * 0.03 * 0.05, 1e-18)
      << "inward faces: negative";
  // A shear (x += 0.7 z) keeps a box's volume; a stretch of y by 1.5 multiplies it.
  Eigen::VectorXd x = box.rest_positions;
  for (int i = 0; i < 8; ++i) x[3 * i] += 0.7 * x[3 * i + 2];
  EXPECT_NEAR(enclosed_volume(box, x), 0.02 * 0.03 * 0.05, 1e-18);
  for (int i = 0; i < 8; ++i) x[3 * i + 1] *= 1.5;
  EXPECT_NEAR(enclosed_volume(box, x), 1.5 * 0.02 * 0.03 * 0.05, 1e-18);
}

TEST(VolumeTerm, IcosahedronVolumeMatchesTheAnalyticPolyhedron) {
  // The level-0 icosphere is the regular icosahedron of circumradius R: edge a = 4 R /
  // sqrt(10 + 2 sqrt 5), volume 5/12 (3 + sqrt 5) a^3.
  const double R = 0.03;
  const SpringModel m = sphere_model(0, 1e3 * R);
  const double a = 4 * R / std::sqrt(10 + 2 * std::sqrt(5.0));
  const double want = 5.0 / 12.0 * (3 + std::sqrt(5.0)) * a * a * a;
  EXPECT_NEAR(enclosed_volume(m, m.rest_positions), want, 1e-12 * want);
  EXPECT_NEAR(m.rest_volume, want, 1e-12 * want);
}

TEST(VolumeTerm, IcosphereVolumeApproachesTheSphereAndScalesWithTheCube) {
  const double R = 0.03, sphere = 4.0 / 3.0 * kPi * R * R * R;
  const SpringModel icosahedron = sphere_model(0, 1e3 * R);
  double last_deficit = (sphere - icosahedron.rest_volume) / sphere;
  for (int level = 1; level <= 4; ++level) {
    const SpringModel m = sphere_model(level, 1e3 * R);
    const double v = enclosed_volume(m, m.rest_positions);
    // The polyhedron is inscribed: a little less than the sphere, by about a quarter as much
    // at each level (the deficit goes as the edge squared).
    const double deficit = (sphere - v) / sphere;
    EXPECT_GT(deficit, 0) << level;
    EXPECT_LT(deficit, 0.35 * last_deficit) << level;
    EXPECT_GT(deficit, 0.2 * last_deficit) << level;
    last_deficit = deficit;
    EXPECT_NEAR(v, tetra_volume(m, m.rest_positions, centre_m()), 1e-13 * v) << level;
    // Scaling about the centre by s scales the volume by s^3; so does building at s R.
    for (double s : {0.5, 1.3, 2.0}) {
      Eigen::VectorXd xs = m.rest_positions;
      for (int i = 0; i < m.num_points(); ++i)
        xs.segment<3>(3 * i) = centre_m() + s * (xs.segment<3>(3 * i) - centre_m());
      EXPECT_NEAR(enclosed_volume(m, xs), s * s * s * v, 1e-12 * v) << level << " s " << s;
      const SpringModel big = sphere_model(level, 1e3 * s * R);
      EXPECT_NEAR(big.rest_volume, s * s * s * v, 1e-12 * v) << level << " s " << s;
    }
  }
  EXPECT_LT(last_deficit, 5e-3);  // level 4: within half a percent of the sphere
}

TEST(VolumeTerm, EnergyIsTheDefinitionAndZeroAtRest) {
  const SpringModel m = sphere_model(2, 30.0);
  const SpringModel bare = without_volume(m);
  EXPECT_EQ(bare.volume_modulus, 0.0);
  EXPECT_EQ(bare.rest_volume, 0.0);
  EXPECT_NEAR(elastic_energy(m, m.rest_positions), 0.0, 1e-15);
  Eigen::VectorXd f = forces(m, m.rest_positions);
  EXPECT_LT(f.cwiseAbs().maxCoeff(), 1e-12);
  const Eigen::VectorXd x = deformed(m, Vec3(1.1, 0.95, 0.8), 1e-3, 7);
  const double v = enclosed_volume(m, x), dv = v - m.rest_volume;
  EXPECT_GT(std::abs(dv), 0.05 * m.rest_volume);
  EXPECT_NEAR(elastic_energy(m, x) - elastic_energy(bare, x), 0.5 * kBulk * dv * dv / m.rest_volume,
              1e-12 * elastic_energy(m, x));
  // No term: no rank-one part either.
  Eigen::VectorXd u;
  EXPECT_EQ(volume_rank_one(bare, x, u), 0.0);
  EXPECT_EQ(u.size(), x.size());
  EXPECT_EQ(u.cwiseAbs().maxCoeff(), 0.0);
}

TEST(VolumeTerm, ForcesAreMinusTheEnergyGradient) {
  for (bool springs : {false, true}) {
    const SpringModel m = sphere_model(2, 30.0, kBulk, springs);
    // Inflated with jitter, and squashed along z and bulged across it.
    for (const Vec3& scale : {Vec3(1.12, 1.12, 1.12), Vec3(1.05, 1.05, 0.7)}) {
      const Eigen::VectorXd x = deformed(m, scale, 1.5e-3, 11);
      ASSERT_GT(std::abs(enclosed_volume(m, x) / m.rest_volume - 1), 0.1)
          << "V must differ from V0";
      // The volume's part of the forces is a large one (a wrong one could not hide behind the
      // springs').
      const Eigen::VectorXd f_volume = forces(m, x) - forces(without_volume(m), x);
      EXPECT_GT(f_volume.norm(), 0.3 * forces(m, x).norm());
      SCOPED_TRACE(springs ? "with springs" : "volume only");
      test::expect_forces_are_minus_the_energy_gradient(m, x, 1);
      // And tightly, relative to the forces' size.
      const Eigen::VectorXd f = forces(m, x);
      const double fmax = f.cwiseAbs().maxCoeff(), h = 1e-7;
      ASSERT_GT(fmax, 1e-3);
      for (int i = 0; i < x.size(); i += 3) {
        Eigen::VectorXd xp = x, xm = x;
        xp[i] += h;
        xm[i] -= h;
        const double fd = -(elastic_energy(m, xp) - elastic_energy(m, xm)) / (2 * h);
        EXPECT_NEAR(f[i], fd, 1e-7 * fmax) << i;
      }
    }
  }
}

TEST(VolumeTerm, RankOnePartIsTheVolumeGradient) {
  const SpringModel m = sphere_model(2, 30.0);
  const Eigen::VectorXd x = deformed(m, Vec3(0.9, 1.1, 1.2), 1e-3, 12);
  Eigen::VectorXd u;
  EXPECT_DOUBLE_EQ(volume_rank_one(m, x, u), kBulk / m.rest_volume);
  ASSERT_EQ(u.size(), x.size());
  const double h = 1e-7;
  for (int i = 0; i < x.size(); ++i) {
    Eigen::VectorXd xp = x, xm = x;
    xp[i] += h;
    xm[i] -= h;
    EXPECT_NEAR(u[i], (enclosed_volume(m, xp) - enclosed_volume(m, xm)) / (2 * h),
                1e-8 * u.cwiseAbs().maxCoeff())
        << i;
  }
  // The volume's forces are the pressure -K (V - V0) / V0 on it.
  const Eigen::VectorXd fv = forces(m, x) - forces(without_volume(m), x);
  const double p = -kBulk * (enclosed_volume(m, x) - m.rest_volume) / m.rest_volume;
  EXPECT_LT((fv - p * u).norm(), 1e-10 * fv.norm());
}

TEST(VolumeTerm, ExactHessianIsTheForceJacobian) {
  for (bool springs : {false, true}) {
    SCOPED_TRACE(springs ? "with springs" : "volume only");
    const SpringModel m = sphere_model(2, 30.0, kBulk, springs);
    for (const Vec3& scale : {Vec3(1.12, 1.12, 1.12), Vec3(1.05, 1.05, 0.7)}) {
      const Eigen::VectorXd x = deformed(m, scale, 1.5e-3, 13);
      const Eigen::SparseMatrix<double> K = stiffness_matrix(m, x, false);
      const Eigen::MatrixXd Kd(K);
      EXPECT_LT((Kd - Kd.transpose()).norm(), 1e-12 * Kd.norm());
      Eigen::VectorXd u;
      const double coef = volume_rank_one(m, x, u);
      ASSERT_GT(coef, 0);
      const Eigen::MatrixXd H = Kd + coef * u * u.transpose();
      const double h = 1e-7;
      double worst = 0, worst_sparse_only = 0, scale_norm = 0;
      for (int j = 0; j < x.size(); j += 2) {
        Eigen::VectorXd xp = x, xm = x;
        xp[j] += h;
        xm[j] -= h;
        const Eigen::VectorXd col = -(forces(m, xp) - forces(m, xm)) / (2 * h);
        scale_norm = std::max(scale_norm, col.norm());
        worst = std::max(worst, (H.col(j) - col).norm());
        worst_sparse_only = std::max(worst_sparse_only, (Kd.col(j) - col).norm());
        EXPECT_LT((H.col(j) - col).norm(), 1e-5 * std::max(1e-3, col.norm())) << "column " << j;
      }
      // The rank-one part is not negligible here: the sparse matrix alone is far off.
      EXPECT_GT(worst_sparse_only, 1e3 * worst)
          << "worst " << worst << " sparse only " << worst_sparse_only;
      EXPECT_GT(worst_sparse_only, 1e-2 * scale_norm);
    }
  }
}

TEST(VolumeTerm, ProjectedStiffnessLeavesTheVolumeTermOut) {
  // With project, the pressure part (indefinite) is left out: only the springs' projected
  // blocks remain, as for the model without the term.
  const SpringModel m = sphere_model(2, 30.0);
  const Eigen::VectorXd x = deformed(m, Vec3(1.1, 1.1, 0.8), 1e-3, 14);
  const Eigen::MatrixXd with(stiffness_matrix(m, x, true)),
      bare(stiffness_matrix(without_volume(m), x, true));
  EXPECT_LT((with - bare).norm(), 1e-12 * bare.norm());
  // The unprojected one differs by the pressure part, which is symmetric and has zero trace
  // (each face's blocks are skew: d2V/dx2 is a sum of cross-product matrices).
  const Eigen::MatrixXd exact(stiffness_matrix(m, x, false)),
      exact_bare(stiffness_matrix(without_volume(m), x, false));
  const Eigen::MatrixXd pressure = exact - exact_bare;
  EXPECT_GT(pressure.norm(), 1e-3 * exact_bare.norm());
  EXPECT_LT((pressure - pressure.transpose()).norm(), 1e-12 * pressure.norm());
  EXPECT_LT(std::abs(pressure.trace()), 1e-12 * pressure.norm());
}

TEST(VolumeTerm, UniformScalingGivesPressureAlongTheVertexNormals) {
  const SpringModel m = sphere_model(2, 30.0, kBulk, false);
  const Vec3 c = centre_m();
  auto scaled = [&](double s) {
    Eigen::VectorXd x = m.rest_positions;
    for (int i = 0; i < m.num_points(); ++i)
      x.segment<3>(3 * i) = c + s * (x.segment<3>(3 * i) - c);
    return x;
  };
  for (double s : {1.1, 0.85}) {
    const Eigen::VectorXd x = scaled(s);
    // V = s^3 V0 exactly, so the pressure is K (s^3 - 1) and the energy K/2 V0 (s^3 - 1)^2.
    const double strain = s * s * s - 1;
    EXPECT_NEAR(enclosed_volume(m, x), s * s * s * m.rest_volume, 1e-13 * m.rest_volume);
    const double energy = 0.5 * kBulk * m.rest_volume * strain * strain;
    EXPECT_NEAR(elastic_energy(m, x), energy, 1e-12 * energy) << s;
    const Eigen::VectorXd f = forces(m, x);
    const TriMesh surface = surface_mesh_mm(m, x);
    const std::vector<Vec3> normals = vertex_normals(surface);
    // Each point's force is the pressure on a third of its faces' area vectors.
    std::vector<Vec3> area(m.num_points(), Vec3::Zero());
    for (const Face& face : m.surface_faces) {
      const Vec3 a = x.segment<3>(3 * face[0]), b = x.segment<3>(3 * face[1]),
                 cc = x.segment<3>(3 * face[2]);
      for (int k = 0; k < 3; ++k) area[face[k]] += 0.5 * (b - a).cross(cc - a);
    }
    Vec3 sum = Vec3::Zero();
    double total = 0;
    for (int i = 0; i < m.num_points(); ++i) {
      const Vec3 fi = f.segment<3>(3 * i);
      sum += fi;
      total += fi.norm();
      EXPECT_LT(fi.cross(normals[i]).norm(), 1e-9 * fi.norm()) << "point " << i << " s " << s;
      // Inflated (s > 1): pulled in; squashed: pushed out.
      EXPECT_LT((s > 1 ? 1 : -1) * fi.dot(normals[i]), 0) << "point " << i << " s " << s;
      EXPECT_LT((fi - (-kBulk * strain / 3) * area[i]).norm(), 1e-10 * fi.norm())
          << "point " << i << " s " << s;
      // Points also move radially under the scaling (out from the centre, along the normal
      // roughly): the force opposes the motion.
      EXPECT_LT((s > 1 ? 1 : -1) * fi.dot(x.segment<3>(3 * i) - c), 0);
    }
    EXPECT_LT(sum.norm(), 1e-12 * total) << "no net force, s " << s;
    // The work of the forces along the scaling path from rest is minus the energy stored
    // (Simpson's rule on f(t) . dx/dt, dx/dt = X - c).
    const Eigen::VectorXd dxdt = scaled(2.0) - scaled(1.0);
    const int n = 64;
    double work = 0;
    for (int k = 0; k <= n; ++k) {
      const double t = 1 + (s - 1) * k / n;
      const double w = (k == 0 || k == n) ? 1 : (k % 2 ? 4 : 2);
      work += w * forces(m, scaled(t)).dot(dxdt);
    }
    work *= (s - 1) / n / 3;
    EXPECT_NEAR(work, -energy, 1e-8 * energy) << s;
  }
}

TEST(VolumeTerm, WorkAlongAPathIsMinusTheEnergyChangeWithSprings) {
  // A conservative total: along a straight path between two deformed states, the work of the
  // forces (springs and volume) is minus the change of energy.
  const SpringModel m = sphere_model(2, 30.0);
  const Eigen::VectorXd a = deformed(m, Vec3(1.1, 1.0, 0.9), 1e-3, 21),
                        b = deformed(m, Vec3(0.9, 1.15, 1.05), 1e-3, 22);
  const int n = 200;
  double work = 0;
  for (int k = 0; k <= n; ++k) {
    const double w = (k == 0 || k == n) ? 1 : (k % 2 ? 4 : 2);
    work += w * forces(m, a + (b - a) * (double(k) / n)).dot(b - a);
  }
  work /= 3.0 * n;
  const double de = elastic_energy(m, b) - elastic_energy(m, a);
  EXPECT_NEAR(work, -de, 1e-7 * std::max(std::abs(de), elastic_energy(m, a)));
}

TEST(VolumeTerm, RigidMotionsChangeNeitherVolumeNorEnergy) {
  const SpringModel m = sphere_model(2, 30.0, kBulk, false);  // springs' anchors are not invariant
  const Eigen::VectorXd x = deformed(m, Vec3(1.15, 0.9, 0.8), 2e-3, 31);
  const double v = enclosed_volume(m, x), e = elastic_energy(m, x);
  ASSERT_GT(e, 0);
  const Eigen::VectorXd f = forces(m, x);
  for (const auto& [R, t] :
       {std::pair<Mat3, Vec3>{Mat3::Identity(), Vec3(0.5, -1.0, 2.0)},
        std::pair<Mat3, Vec3>{rotation(0.7, Vec3(1, 2, -0.5)), Vec3::Zero()},
        std::pair<Mat3, Vec3>{rotation(2.5, Vec3(-0.3, 0.1, 1)), Vec3(-0.05, 0.02, 0.1)}}) {
    Eigen::VectorXd y = x;
    for (int i = 0; i < m.num_points(); ++i) y.segment<3>(3 * i) = R * x.segment<3>(3 * i) + t;
    // Moved 2 m from its rest place, the sum's terms are 1e5 times the volume: rounding
    // (which differs between compilers' contractions) leaves about 1e-11 of it.
    EXPECT_NEAR(enclosed_volume(m, y), v, 1e-10 * v);
    EXPECT_NEAR(elastic_energy(m, y), e, 1e-9 * e);
    // The forces turn with the body.
    const Eigen::VectorXd g = forces(m, y);
    for (int i = 0; i < m.num_points(); ++i)
      EXPECT_LT((g.segment<3>(3 * i) - R * f.segment<3>(3 * i)).norm(),
                1e-8 * f.cwiseAbs().maxCoeff())
          << i;
  }
  // A reflection turns the surface inside out: the same volume, negated.
  Eigen::VectorXd mirrored = x;
  for (int i = 0; i < m.num_points(); ++i) mirrored[3 * i] = -mirrored[3 * i];
  EXPECT_NEAR(enclosed_volume(m, mirrored), -v, 1e-12 * v);
}

TEST(VolumeTerm, VolumeForcesHaveNoNetForceOrTorque) {
  const SpringModel m = sphere_model(2, 30.0, kBulk, false);
  for (std::uint32_t seed : {41u, 42u, 43u}) {
    // Far from a sphere: squashed, stretched and crumpled by 4 mm jitter.
    const Eigen::VectorXd x = deformed(m, Vec3(1.3, 0.8, 0.6), 4e-3, seed);
    const Eigen::VectorXd f = forces(m, x);
    Vec3 sum = Vec3::Zero(), torque = Vec3::Zero();
    double scale = 0, moment = 0;
    for (int i = 0; i < m.num_points(); ++i) {
      const Vec3 fi = f.segment<3>(3 * i), r = x.segment<3>(3 * i);
      sum += fi;
      torque += r.cross(fi);
      scale += fi.norm();
      moment += r.norm() * fi.norm();
    }
    ASSERT_GT(scale, 1e-3);
    EXPECT_LT(sum.norm(), 1e-12 * scale) << seed;
    EXPECT_LT(torque.norm(), 1e-12 * moment) << seed;
  }
}

TEST(VolumeTerm, ValidationRejectsABadVolumeTerm) {
  const SpringModel good = sphere_model(1, 30.0);
  EXPECT_EQ(validate_model(good), "");
  EXPECT_EQ(validate_model(without_volume(good)), "");
  auto expect_problem = [&](const SpringModel& m, const std::string& fragment) {
    const std::string p = validate_model(m);
    EXPECT_NE(p.find(fragment), std::string::npos) << p;
    EXPECT_THROW(require_valid_model(m, "model.json"), InputError);
  };
  SpringModel m = good;
  m.volume_modulus = -1;
  expect_problem(m, "volume");
  m.volume_modulus = std::nan("");
  expect_problem(m, "volume");
  m.volume_modulus = std::numeric_limits<double>::infinity();
  expect_problem(m, "volume");
  // V0 that is not the faces' volume at rest.
  m = good;
  m.rest_volume *= 1.01;
  expect_problem(m, "volume");
  // Faces wound inward enclose a negative volume.
  m = good;
  for (Face& f : m.surface_faces) std::swap(f[1], f[2]);
  set_volume_modulus(m, kBulk);
  EXPECT_LT(m.rest_volume, 0);
  expect_problem(m, "volume");
  // A term without faces encloses nothing.
  m = good;
  m.surface_faces.clear();
  expect_problem(m, "volume");
}

TEST(VolumeTerm, ModelFileRoundTripsTheModulus) {
  const SpringModel m = sphere_model(2, 30.0, 3.5e4);
  const nlohmann::json doc = model_to_json(m);
  ASSERT_TRUE(doc.contains("volume"));
  EXPECT_EQ(doc["volume"]["modulus"].get<double>(), 3.5e4);
  const SpringModel back = model_from_json(doc, "m.json");
  EXPECT_EQ(back.volume_modulus, 3.5e4);
  EXPECT_NEAR(back.rest_volume, m.rest_volume, 1e-15 * m.rest_volume);
  EXPECT_EQ(validate_model(back), "");
  // Through a file too, and the energy at a deformed state is the same.
  test::TempDir dir("volume-term");
  write_model((dir / "model.json").string(), m);
  const SpringModel read = read_model((dir / "model.json").string());
  EXPECT_EQ(read.volume_modulus, 3.5e4);
  EXPECT_NEAR(read.rest_volume, m.rest_volume, 1e-15 * m.rest_volume);
  const Eigen::VectorXd x = deformed(m, Vec3(1.1, 1.0, 0.8), 1e-3, 51);
  EXPECT_NEAR(elastic_energy(read, x), elastic_energy(m, x), 1e-12 * elastic_energy(m, x));
  // A model without the term writes none and reads back none.
  const nlohmann::json bare = model_to_json(without_volume(m));
  EXPECT_FALSE(bare.contains("volume"));
  EXPECT_EQ(model_from_json(bare, "m.json").volume_modulus, 0.0);
  // An explicit zero modulus is no term.
  nlohmann::json zero = bare;
  zero["volume"] = {{"modulus", 0}};
  const SpringModel z = model_from_json(zero, "m.json");
  EXPECT_EQ(z.volume_modulus, 0.0);
  EXPECT_EQ(elastic_energy(z, x), elastic_energy(without_volume(m), x));
}

TEST(VolumeTerm, ReadingRejectsABadVolumeField) {
  const nlohmann::json doc = model_to_json(sphere_model(1, 30.0));
  auto expect_bad = [&](const nlohmann::json& volume) {
    nlohmann::json bad = doc;
    bad["volume"] = volume;
    SCOPED_TRACE(volume.dump());
    expect_input_error([&] { model_from_json(bad, "kidney.json"); }, {"kidney.json", "volume"});
  };
  expect_bad({{"modulus", -1}});
  expect_bad("x");
  expect_bad({{"modulus", "stiff"}});
  expect_bad(nlohmann::json::object());
  expect_bad(nlohmann::json::array({1e4}));
  expect_bad(1e4);
  // A term needs faces to enclose its volume.
  nlohmann::json faceless = doc;
  faceless.erase("surface_faces");
  faceless["volume"] = {{"modulus", 1e4}};
  expect_input_error([&] { model_from_json(faceless, "kidney.json"); }, {"kidney.json", "volume"});
}
