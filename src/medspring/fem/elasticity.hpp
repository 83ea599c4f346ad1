#pragma once
/// @file elasticity.hpp
/// @brief Hyperelastic materials of the finite-element reference, as functions of the
/// deformation gradient F (3x3) of a linear tetrahedron.
///
/// Compressible neo-Hookean (Bonet & Wood 2008, eq. 6.27):
///     psi = mu/2 (tr(F^T F) - 3) - mu ln J + lambda/2 (ln J)^2,          J = det F > 0
///     P   = mu F + (lambda ln J - mu) F^-T
/// Neo-Hookean with the isochoric split (Simo & Hughes 1998; CalculiX's, Abaqus's and FEBio's
/// `NEO HOOKE`, with C10 = mu/2 and D1 = 2/K):
///     psi = mu/2 (J^-2/3 I1 - 3) + K/2 (J - 1)^2,        I1 = tr(F^T F), K = lambda + 2 mu / 3
///     P   = mu J^-2/3 (F - I1/3 F^-T) + K (J - 1) J F^-T
/// Corotational linear (McAdams et al. 2011), with F = R S its polar decomposition:
///     psi = mu |F - R|^2 + lambda/2 (tr S - 3)^2
///     P   = 2 mu (F - R) + lambda (tr S - 3) R
/// Both reduce to linear elasticity with Lame constants (mu, lambda) for small strains. Their
/// tangents dP/dF are exact (the corotational one includes R's change), so Newton converges
/// quadratically; `project_psd` clamps a tangent's negative eigenvalues for Newton steps far
/// from equilibrium (Teran et al. 2005). Matrices act on vec(F), column-major: entry (i, j) of
/// F is component i + 3 j.

#include <Eigen/Core>
#include <string>

#include "medspring/core/types.hpp"

namespace medspring {

using Mat9 = Eigen::Matrix<double, 9, 9>;

/// NeoHookean: the compressible form above; NeoHookeanIsochoric: the isochoric split.
enum class Material { NeoHookean, NeoHookeanIsochoric, Corotational };

/// @brief Parses "neo-hookean" (also "neohookean", "nh"), "neo-hookean-isochoric" (also
/// "isochoric") or "corotational" (also "corot").
/// @throws InputError naming `flag` otherwise
Material parse_material(const std::string& name, const std::string& flag = "--material");
const char* material_name(Material m);

/// @brief Lame constants (Pa).
struct Lame {
  double mu = 0, lambda = 0;
};
/// @brief From Young's modulus E (Pa) and Poisson's ratio nu.
/// @throws InputError(where, ...) unless E > 0 and -1 < nu < 1/2
Lame lame_from_young(double E, double nu, const std::string& where = "material");
/// @brief The bulk modulus K = lambda + 2 mu / 3 (Pa).
double bulk_modulus(const Lame& p);

/// @brief Strain energy density (J/m^3); +infinity for both neo-Hookean forms when det F <= 0
/// (inverted).
double strain_energy_density(Material m, const Mat3& F, const Lame& p);
/// @brief First Piola-Kirchhoff stress dpsi/dF (Pa).
Mat3 first_piola(Material m, const Mat3& F, const Lame& p);
/// @brief The tangent dP/dF, exact.
Mat9 piola_tangent(Material m, const Mat3& F, const Lame& p);
/// @brief `a` with its negative eigenvalues set to zero.
Mat9 project_psd(const Mat9& a);

/// @brief Polar decomposition F = R S, R a rotation (det +1) even when det F < 0.
void polar_decomposition(const Mat3& F, Mat3& R, Mat3& S);

}  // namespace medspring
