#include "medspring/model/cluster_rotation.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>

namespace medspring {

namespace {

// F = U diag(sigma) V^T with U V^T a proper rotation: sigma's last entry turns negative when
// F is a reflection (or inverted cluster), as the proper best rotation needs.
void signed_svd(const Mat3& F, Mat3& U, Vec3& sigma, Mat3& V) {
  Eigen::JacobiSVD<Mat3> svd(F, Eigen::ComputeFullU | Eigen::ComputeFullV);
  U = svd.matrixU();
  V = svd.matrixV();
  sigma = svd.singularValues();
  if ((U * V.transpose()).determinant() < 0) {
    U.col(2) = -U.col(2);
    sigma[2] = -sigma[2];
  }
}

}  // namespace

Mat3 best_rotation(const Mat3& F) {
  if (F.squaredNorm() == 0) return Mat3::Identity();
  // F^T F = V diag(sigma^2) V^T in closed form (a tenth of Jacobi's SVD, which the solvers paid
  // per cluster and step): u_i = F v_i / sigma_i for the two largest, u_3 = u_1 x u_2, so that
  // U V^T is proper with V proper and sigma_3 takes F's sign (planar clusters, sigma_3 = 0,
  // included). Squaring F costs precision; Newton steps on the rotation restore it. Clusters
  // whose second singular value is under 1e-4 of the first (springs nearly on one line) take
  // the SVD.
  Eigen::SelfAdjointEigenSolver<Mat3> eig;
  eig.computeDirect(F.transpose() * F);  // ascending eigenvalues
  const Vec3 lambda = eig.eigenvalues();
  if (eig.info() == Eigen::Success && lambda.allFinite() && lambda[1] > 1e-8 * lambda[2]) {
    // V orthonormal and proper (within a repeated eigenvalue's plane any basis will do).
    const Vec3 v1 = eig.eigenvectors().col(2).normalized();
    const Vec3 v2 =
        (eig.eigenvectors().col(1) - v1.dot(eig.eigenvectors().col(1)) * v1).normalized();
    Mat3 V;
    V << v1, v2, v1.cross(v2);
    const Vec3 u1 = (F * V.col(0)).normalized();
    const Vec3 u2 = (F * V.col(1) - u1.dot(F * V.col(1)) * u1).normalized();
    Mat3 U;
    U << u1, u2, u1.cross(u2);
    if (U.allFinite()) {
      Eigen::Quaterniond q(Mat3(U * V.transpose()));
      refine_rotation(F, q, 3);
      return q.toRotationMatrix();
    }
  }
  Mat3 U, V;
  Vec3 sigma;
  signed_svd(F, U, sigma, V);
  return U * V.transpose();
}

namespace {

// A w = g for symmetric A by its adjugate, one division (Eigen's LLT of a 3x3 is a call and
// three square roots per Newton step, which every cluster pays every solver iteration). False
// where A is not positive definite (leading minors a, a d - b^2 and det A, Sylvester).
bool solve_spd3(const Mat3& A, const Vec3& g, Vec3& w) {
  const double a = A(0, 0), b = A(1, 0), c = A(2, 0), d = A(1, 1), e = A(2, 1), f = A(2, 2);
  const double c00 = d * f - e * e, c01 = c * e - b * f, c02 = b * e - c * d;
  const double c11 = a * f - c * c, c12 = b * c - a * e, c22 = a * d - b * b;
  const double det = a * c00 + b * c01 + c * c02;
  if (!(a > 0 && c22 > 0 && det > 0)) return false;
  const double inv = 1.0 / det;
  w[0] = (c00 * g[0] + c01 * g[1] + c02 * g[2]) * inv;
  w[1] = (c01 * g[0] + c11 * g[1] + c12 * g[2]) * inv;
  w[2] = (c02 * g[0] + c12 * g[1] + c22 * g[2]) * inv;
  return true;
}

}  // namespace

bool refine_rotation(const Mat3& F, Eigen::Quaterniond& q, int iterations) {
  // Newton on tr((R exp[w])^T F) over the body-cluster rotation vector w: with G = R^T F, the
  // gradient is the axial vector of G - G^T and the Hessian sym(G) - tr(G) I. Near the
  // optimum that Hessian is negative definite and the steps converge quadratically; where it
  // is not, a plain gradient step scaled by 1 / tr(G) (Mueller et al. 2016) goes uphill instead.
  for (int it = 0; it < iterations; ++it) {
    const Mat3 G = q.toRotationMatrix().transpose() * F;
    const Vec3 g(G(2, 1) - G(1, 2), G(0, 2) - G(2, 0), G(1, 0) - G(0, 1));
    const Mat3 A = G.trace() * Mat3::Identity() - 0.5 * (G + G.transpose());
    Vec3 w;
    if (!solve_spd3(A, g, w)) w = g / (std::abs(G.trace()) + 1e-300);
    const double angle = w.norm();
    if (!(angle > 1e-15)) return angle <= 1e-15;  // a NaN is no convergence
    // exp(w) as the quaternion (1, w / 2), normalised: a turn by 2 atan(|w| / 2) about w, which
    // matches exp(w) to second order (Newton stays quadratic) without a sine and a cosine, and
    // never turns by more than half a turn however long a gradient step is.
    q = q * Eigen::Quaterniond(1.0, 0.5 * w[0], 0.5 * w[1], 0.5 * w[2]);
    q.normalize();
    // Newton's error after a step is about the step squared: below 1e-8 rad, done to rounding.
    if (angle < 1e-8) return true;
  }
  return false;
}

std::vector<Mat3> cluster_matrices(const SpringModel& m, const Eigen::VectorXd& x) {
  std::vector<Mat3> F(m.clusters, Mat3::Zero());
  for (const Spring& s : m.springs)
    if (s.cluster >= 0) F[s.cluster] += s.stiffness * s.vector(x) * s.rest_vector.transpose();
  return F;
}

std::vector<Mat3> cluster_rotations(const SpringModel& m, const Eigen::VectorXd& x) {
  std::vector<Mat3> R = cluster_matrices(m, x);
  for (Mat3& r : R) r = best_rotation(r);
  return R;
}

RotationCurvature rotation_curvature(const Mat3& F) {
  RotationCurvature c;
  if (F.squaredNorm() == 0) return c;
  Vec3 sigma;
  signed_svd(F, c.U, sigma, c.V);
  for (int p = 0; p < 3; ++p) {
    const double s =
        sigma[RotationCurvature::kPairs[p][0]] + sigma[RotationCurvature::kPairs[p][1]];
    c.weight[p] = std::abs(s) < 1e-300 ? 0.0 : 1.0 / s;
  }
  return c;
}

}  // namespace medspring
