#include "medspring/fem/elasticity.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <limits>

#include "medspring/core/error.hpp"

namespace medspring {

Material parse_material(const std::string& name, const std::string& flag) {
  if (name == "neo-hookean" || name == "neohookean" || name == "nh") return Material::NeoHookean;
  if (name == "neo-hookean-isochoric" || name == "isochoric") return Material::NeoHookeanIsochoric;
  if (name == "corotational" || name == "corot") return Material::Corotational;
  throw InputError(
      flag + " " + name,
      "is not a material: expected neo-hookean, neo-hookean-isochoric or corotational");
}

const char* material_name(Material m) {
  switch (m) {
    case Material::NeoHookean:
      return "neo-hookean";
    case Material::NeoHookeanIsochoric:
      return "neo-hookean-isochoric";
    case Material::Corotational:
      break;
  }
  return "corotational";
}

Lame lame_from_young(double E, double nu, const std::string& where) {
  if (!(E > 0) || !std::isfinite(E))
    throw InputError(
        where,
        "Young's modulus must be a positive number of pascals (soft tissue: 1e3 to 1e5), got " +
            std::to_string(E));
  if (!(nu > -1 && nu < 0.5))
    throw InputError(where,
                     "Poisson's ratio must lie in (-1, 0.5) (soft tissue: 0.4 to 0.49), got " +
                         std::to_string(nu));
  return {E / (2 * (1 + nu)), E * nu / ((1 + nu) * (1 - 2 * nu))};
}

void polar_decomposition(const Mat3& F, Mat3& R, Mat3& S) {
  Eigen::JacobiSVD<Mat3> svd(F, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 U = svd.matrixU(), V = svd.matrixV();
  Vec3 sigma = svd.singularValues();
  // The rotation variant: reflections go into the smallest singular value, so R stays proper.
  if (U.determinant() < 0) {
    U.col(2) *= -1;
    sigma(2) *= -1;
  }
  if (V.determinant() < 0) {
    V.col(2) *= -1;
    sigma(2) *= -1;
  }
  R = U * V.transpose();
  S = V * sigma.asDiagonal() * V.transpose();
}

namespace {

Mat3 basis(int k) {
  Mat3 e = Mat3::Zero();
  e(k % 3, k / 3) = 1;
  return e;
}

Mat3 cross_matrix(const Vec3& w) {
  Mat3 m;
  m << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return m;
}

}  // namespace

double bulk_modulus(const Lame& p) {
  return p.lambda + 2 * p.mu / 3;
}

double strain_energy_density(Material m, const Mat3& F, const Lame& p) {
  if (m == Material::NeoHookeanIsochoric) {
    const double J = F.determinant();
    if (!(J > 0)) return std::numeric_limits<double>::infinity();
    return 0.5 * p.mu * (std::pow(J, -2.0 / 3) * F.squaredNorm() - 3) +
           0.5 * bulk_modulus(p) * (J - 1) * (J - 1);
  }
  if (m == Material::NeoHookean) {
    const double J = F.determinant();
    if (!(J > 0)) return std::numeric_limits<double>::infinity();
    const double lnJ = std::log(J);
    return 0.5 * p.mu * (F.squaredNorm() - 3) - p.mu * lnJ + 0.5 * p.lambda * lnJ * lnJ;
  }
  Mat3 R, S;
  polar_decomposition(F, R, S);
  const double tr = S.trace() - 3;
  return p.mu * (F - R).squaredNorm() + 0.5 * p.lambda * tr * tr;
}

Mat3 first_piola(Material m, const Mat3& F, const Lame& p) {
  if (m == Material::NeoHookeanIsochoric) {
    const double J = F.determinant();
    const Mat3 FinvT = F.inverse().transpose();
    return p.mu * std::pow(J, -2.0 / 3) * (F - F.squaredNorm() / 3 * FinvT) +
           bulk_modulus(p) * (J - 1) * J * FinvT;
  }
  if (m == Material::NeoHookean) {
    const double J = F.determinant();
    const Mat3 FinvT = F.inverse().transpose();
    return p.mu * F + (p.lambda * std::log(J) - p.mu) * FinvT;
  }
  Mat3 R, S;
  polar_decomposition(F, R, S);
  return 2 * p.mu * (F - R) + p.lambda * (S.trace() - 3) * R;
}

Mat9 piola_tangent(Material m, const Mat3& F, const Lame& p) {
  Mat9 a;
  if (m == Material::NeoHookeanIsochoric) {
    // With d = F^-T : dF (J's relative change) and dF^-T = -F^-T dF^T F^-T:
    // dP = mu J^-2/3 [dF - 2/3 (F : dF) F^-T + I1/3 F^-T dF^T F^-T - 2/3 d (F - I1/3 F^-T)]
    //    + K [(2 J - 1) J d F^-T - (J - 1) J F^-T dF^T F^-T]
    const double J = F.determinant(), I1 = F.squaredNorm(), K = bulk_modulus(p);
    const double c = p.mu * std::pow(J, -2.0 / 3);
    const Mat3 FinvT = F.inverse().transpose();
    const Mat3 deviatoric = F - I1 / 3 * FinvT;
    for (int k = 0; k < 9; ++k) {
      const Mat3 dF = basis(k);
      const double d = FinvT.cwiseProduct(dF).sum();
      const Mat3 turn = FinvT * dF.transpose() * FinvT;
      const Mat3 dP = c * (dF - 2.0 / 3 * F.cwiseProduct(dF).sum() * FinvT + I1 / 3 * turn -
                           2.0 / 3 * d * deviatoric) +
                      K * ((2 * J - 1) * J * d * FinvT - (J - 1) * J * turn);
      a.col(k) = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(dP.data());
    }
    return a;
  }
  if (m == Material::NeoHookean) {
    // dP = mu dF + lambda (F^-T : dF) F^-T - (lambda ln J - mu) F^-T dF^T F^-T
    const Mat3 FinvT = F.inverse().transpose();
    const double c = p.lambda * std::log(F.determinant()) - p.mu;
    for (int k = 0; k < 9; ++k) {
      const Mat3 dF = basis(k);
      const Mat3 dP = p.mu * dF + p.lambda * FinvT.cwiseProduct(dF).sum() * FinvT -
                      c * FinvT * dF.transpose() * FinvT;
      a.col(k) = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(dP.data());
    }
    return a;
  }
  // dP = 2 mu (dF - dR) + lambda (R : dF) R + lambda (tr S - 3) dR, with dR = R [w]x and
  // [w]x S + S [w]x = R^T dF - dF^T R, that is ((tr S) I - S) w = axial(R^T dF - dF^T R).
  Mat3 R, S;
  polar_decomposition(F, R, S);
  const double tr = S.trace() - 3;
  const Mat3 G = S.trace() * Mat3::Identity() - S;
  // G is singular only when two singular values sum to zero (a flat or inverted element);
  // there R jumps, and a pseudo-inverse keeps the tangent finite.
  const Eigen::CompleteOrthogonalDecomposition<Mat3> Ginv(G);
  for (int k = 0; k < 9; ++k) {
    const Mat3 dF = basis(k);
    const Mat3 M = R.transpose() * dF - dF.transpose() * R;
    const Vec3 w = Ginv.solve(Vec3(M(2, 1), M(0, 2), M(1, 0)));
    const Mat3 dR = R * cross_matrix(w);
    const Mat3 dP =
        2 * p.mu * (dF - dR) + p.lambda * R.cwiseProduct(dF).sum() * R + p.lambda * tr * dR;
    a.col(k) = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(dP.data());
  }
  return a;
}

Mat9 project_psd(const Mat9& a) {
  const Eigen::SelfAdjointEigenSolver<Mat9> eig(0.5 * (a + a.transpose()));
  if (eig.eigenvalues().minCoeff() >= 0) return a;
  return eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).asDiagonal() *
         eig.eigenvectors().transpose();
}

}  // namespace medspring
