// The materials against their definitions: rest state, small-strain limit, rotation invariance,
// and the stress and tangent against finite differences of the energy.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "expect_input_error.hpp"
#include "medspring/fem/elasticity.hpp"

namespace medspring {
namespace {

const Lame kLame = lame_from_young(5e3, 0.45);
const Material kMaterials[] = {Material::NeoHookean, Material::NeoHookeanIsochoric,
                               Material::Corotational};

Mat3 random_deformation(std::mt19937& rng, double amount) {
  std::uniform_real_distribution<double> u(-amount, amount);
  for (;;) {
    Mat3 F = Mat3::Identity();
    for (int k = 0; k < 9; ++k) F(k % 3, k / 3) += u(rng);
    if (F.determinant() > 0.3) return F;
  }
}

Mat3 vec_matrix(int k) {
  Mat3 e = Mat3::Zero();
  e(k % 3, k / 3) = 1;
  return e;
}

TEST(Elasticity, RestStateHasNoEnergyOrStress) {
  for (Material m : kMaterials) {
    EXPECT_NEAR(strain_energy_density(m, Mat3::Identity(), kLame), 0, 1e-12) << material_name(m);
    EXPECT_LT(first_piola(m, Mat3::Identity(), kLame).norm(), 1e-9) << material_name(m);
  }
}

TEST(Elasticity, SmallStrainsFollowHookesLaw) {
  // dP/dF at rest maps a strain e to 2 mu sym(e) + lambda tr(e) I, and a small rotation to nothing.
  for (Material m : kMaterials) {
    const Mat9 a = piola_tangent(m, Mat3::Identity(), kLame);
    Mat3 e;
    e << 0.3, 0.1, -0.2, 0.1, -0.4, 0.05, -0.2, 0.05, 0.7;
    Mat3 w;
    w << 0, -0.2, 0.1, 0.2, 0, -0.3, -0.1, 0.3, 0;
    const Mat3 want = 2 * kLame.mu * e + kLame.lambda * e.trace() * Mat3::Identity();
    Eigen::Matrix<double, 9, 1> ve = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(e.data());
    Eigen::Matrix<double, 9, 1> vw = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(w.data());
    const Eigen::Matrix<double, 9, 1> got = a * ve;
    EXPECT_LT((Eigen::Map<const Mat3>(got.data()) - want).norm(), 1e-9 * want.norm())
        << material_name(m);
    EXPECT_LT((a * vw).norm(), 1e-9 * kLame.lambda) << material_name(m);
  }
}

TEST(Elasticity, EnergyAndStressAreRotationInvariant) {
  std::mt19937 rng(3);
  for (Material m : kMaterials)
    for (int trial = 0; trial < 20; ++trial) {
      const Mat3 F = random_deformation(rng, 0.4);
      const Mat3 Q =
          Eigen::AngleAxisd(0.3 + trial, Vec3(1, 2, -0.5).normalized()).toRotationMatrix();
      const double psi = strain_energy_density(m, F, kLame);
      EXPECT_NEAR(strain_energy_density(m, Q * F, kLame), psi, 1e-9 * (1 + psi))
          << material_name(m);
      EXPECT_LT((first_piola(m, Q * F, kLame) - Q * first_piola(m, F, kLame)).norm(),
                1e-8 * kLame.lambda)
          << material_name(m);
    }
}

TEST(Elasticity, StressIsTheEnergysDerivative) {
  std::mt19937 rng(5);
  const double h = 1e-6;
  for (Material m : kMaterials)
    for (int trial = 0; trial < 20; ++trial) {
      const Mat3 F = random_deformation(rng, 0.4);
      const Mat3 P = first_piola(m, F, kLame);
      for (int k = 0; k < 9; ++k) {
        const double fd = (strain_energy_density(m, F + h * vec_matrix(k), kLame) -
                           strain_energy_density(m, F - h * vec_matrix(k), kLame)) /
                          (2 * h);
        EXPECT_NEAR(P(k % 3, k / 3), fd, 1e-6 * (kLame.lambda + P.norm()))
            << material_name(m) << " entry " << k;
      }
    }
}

TEST(Elasticity, TangentIsTheStresssDerivative) {
  std::mt19937 rng(7);
  const double h = 1e-6;
  for (Material m : kMaterials)
    for (int trial = 0; trial < 20; ++trial) {
      const Mat3 F = random_deformation(rng, 0.4);
      const Mat9 a = piola_tangent(m, F, kLame);
      for (int k = 0; k < 9; ++k) {
        const Mat3 fd = (first_piola(m, F + h * vec_matrix(k), kLame) -
                         first_piola(m, F - h * vec_matrix(k), kLame)) /
                        (2 * h);
        const Eigen::Matrix<double, 9, 1> col = a.col(k);
        EXPECT_LT((Eigen::Map<const Mat3>(col.data()) - fd).norm(), 1e-5 * a.norm())
            << material_name(m) << " column " << k;
      }
      EXPECT_LT((a - a.transpose()).norm(), 1e-8 * a.norm())
          << material_name(m) << ": the tangent of an energy is symmetric";
    }
}

TEST(Elasticity, NeoHookeanRefusesInversionAndCorotationalDoesNot) {
  Mat3 F = Mat3::Identity();
  F(2, 2) = -0.5;
  EXPECT_TRUE(std::isinf(strain_energy_density(Material::NeoHookean, F, kLame)));
  EXPECT_TRUE(std::isinf(strain_energy_density(Material::NeoHookeanIsochoric, F, kLame)));
  EXPECT_TRUE(std::isfinite(strain_energy_density(Material::Corotational, F, kLame)));
  EXPECT_GT(strain_energy_density(Material::Corotational, F, kLame),
            strain_energy_density(Material::Corotational, Mat3::Identity(), kLame));
}

TEST(Elasticity, PolarDecompositionGivesAProperRotation) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    Mat3 F = random_deformation(rng, 0.5);
    if (trial % 2) F.col(0) *= -1;  // a reflection: R must still be a rotation
    Mat3 R, S;
    polar_decomposition(F, R, S);
    EXPECT_LT((R * R.transpose() - Mat3::Identity()).norm(), 1e-12);
    EXPECT_NEAR(R.determinant(), 1, 1e-12);
    EXPECT_LT((S - S.transpose()).norm(), 1e-12);
    EXPECT_LT((R * S - F).norm(), 1e-12);
  }
}

TEST(Elasticity, ProjectionClampsOnlyNegativeModes) {
  Mat3 F = Mat3::Identity();
  F(0, 0) =
      0.4;  // strong compression: the neo-Hookean tangent is still convex, the corotational not
  F(1, 0) = 0.6;
  const Mat9 a = piola_tangent(Material::Corotational, F, kLame);
  ASSERT_LT(Eigen::SelfAdjointEigenSolver<Mat9>(a).eigenvalues().minCoeff(), 0)
      << "the case must need projecting";
  const Mat9 p = project_psd(a);
  EXPECT_GE(Eigen::SelfAdjointEigenSolver<Mat9>(p).eigenvalues().minCoeff(), -1e-9 * a.norm());
  const Mat9 spd = p + 1e-3 * a.norm() * Mat9::Identity();
  EXPECT_LT((project_psd(spd) - spd).norm(), 1e-12 * spd.norm());
}

TEST(Elasticity, TheIsochoricFormSplitsShapeFromVolume) {
  // A change of volume alone (F = s I) costs only K/2 (J - 1)^2; a change of shape at constant
  // volume only mu/2 (I1 - 3), whatever its size; CalculiX's C10 = mu/2 and D1 = 2/K.
  const double K = bulk_modulus(kLame);
  EXPECT_NEAR(K, kLame.lambda + 2 * kLame.mu / 3, 1e-9);
  for (double s : {0.9, 1.05, 1.2}) {
    const double J = s * s * s;
    EXPECT_NEAR(strain_energy_density(Material::NeoHookeanIsochoric, s * Mat3::Identity(), kLame),
                K / 2 * (J - 1) * (J - 1), 1e-9 * K);
  }
  for (double a : {0.7, 1.3, 2.0}) {
    const Mat3 F = Vec3(a, 1 / std::sqrt(a), 1 / std::sqrt(a)).asDiagonal();
    EXPECT_NEAR(strain_energy_density(Material::NeoHookeanIsochoric, F, kLame),
                kLame.mu / 2 * (F.squaredNorm() - 3), 1e-9 * kLame.mu);
  }
  EXPECT_EQ(parse_material("isochoric"), Material::NeoHookeanIsochoric);
  EXPECT_EQ(parse_material(material_name(Material::NeoHookeanIsochoric)),
            Material::NeoHookeanIsochoric);
}

TEST(Elasticity, LameConstantsFromYoungsModulus) {
  const Lame l = lame_from_young(5e3, 0.45);
  EXPECT_NEAR(l.mu, 5e3 / 2.9, 1e-9);
  EXPECT_NEAR(l.lambda, 5e3 * 0.45 / (1.45 * 0.1), 1e-6);
  test::expect_input_error([] { lame_from_young(-5, 0.3, "--E"); }, {"--E", "positive"});
  test::expect_input_error([] { lame_from_young(5e3, 0.5, "--nu"); }, {"--nu", "0.5"});
  test::expect_input_error([] { parse_material("rubber"); }, {"rubber", "neo-hookean"});
}

}  // namespace
}  // namespace medspring
