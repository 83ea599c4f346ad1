#pragma once
/// @file spring_model.hpp
/// @brief A spring network over point masses: the model every solver steps.
///
/// One kind of spring covers every family the paper uses. A spring acts on the vector
///     d = sum_k w_k x_{p_k} + b        (up to three points, plus a constant)
/// with energy 1/2 k (|d| - L)^2 and a damper c on the rate of |d|:
///   - structural spring i-j:      d = x_i - x_j                 (w = +1, -1)
///   - angular spring A to mid PQ: d = x_A - (x_P + x_Q) / 2      (w = +1, -1/2, -1/2)
///   - return spring to anchor a:  d = x_i - a, L = 0             (w = +1, b = -a)
///   - skeleton edges and spokes of the hybrid model are structural springs of their own family.
/// A spring may belong to a cluster (the hybrid's spokes of one medial atom). A clustered spring
/// keeps its rest vector d0 turned with its cluster instead of only its length: energy 1/2 k |d - R
/// d0|^2, R the rotation that best fits all of the cluster's springs (shape matching, Mueller et
/// al. 2005; see cluster_rotation.hpp). So a spoke resists swinging about its atom, not just
/// stretching. Units are SI: metres, kilograms, seconds, newtons.

#include <Eigen/Core>
#include <array>
#include <initializer_list>
#include <string>
#include <vector>

#include "medspring/core/types.hpp"

namespace medspring {

/// @brief Spring families, for parameters per family and for reports.
enum class SpringFamily : int { Structural = 0, Angular = 1, Return = 2, Skeleton = 3, Tie = 4 };
constexpr int kSpringFamilies = 5;

/// @brief Whether springs of family `f` belong to the hybrid's interior (skeleton and ties),
/// not to the surface.
constexpr bool is_interior(SpringFamily f) {
  return f == SpringFamily::Skeleton || f == SpringFamily::Tie;
}

/// @brief Lower-case name of a family ("structural", ...).
const char* family_name(SpringFamily f);

/// @brief Stiffness and damper of one spring family: the nominal values each spring of the
/// family scales (an angular spring at odd valence, for instance, has half of them).
struct FamilyParameters {
  double stiffness = 0;  ///< k (N/m)
  double damping = 0;    ///< c (N s/m), on the spring's rate of change of length
};

/// @brief One spring: a weighted stencil of up to three points, rest length, stiffness, damper.
struct Spring {
  std::array<int, 3> points = {-1, -1, -1};   ///< point indices; unused slots are -1
  std::array<double, 3> weights = {0, 0, 0};  ///< stencil weights w_k
  int count = 0;                              ///< points used (1 to 3)
  Vec3 offset = Vec3::Zero();                 ///< constant b (m)
  double rest = 0;                            ///< rest length L (m)
  double stiffness = 0;                       ///< k (N/m)
  double damping = 0;                         ///< c (N s/m), on the rate of change of |d|
  SpringFamily family = SpringFamily::Structural;
  int cluster = -1;                 ///< cluster index, or -1 (a plain spring)
  Vec3 rest_vector = Vec3::Zero();  ///< d at rest (m); used when clustered

  /// @brief d = sum w_k x_k + b for positions x (3n, stacked).
  Vec3 vector(const Eigen::VectorXd& x) const {
    Vec3 d = offset;
    for (int k = 0; k < count; ++k) d += weights[k] * x.segment<3>(3 * points[k]);
    return d;
  }
};

/// @brief A spring of `family` on the stencil (point, weight) pairs plus `offset`, with its
/// rest length as at positions `x0` (zero for return springs) and `scale` times the family's
/// parameters `p`.
Spring make_spring(std::initializer_list<std::pair<int, double>> stencil, const Vec3& offset,
                   SpringFamily family, const FamilyParameters& p, const Eigen::VectorXd& x0,
                   double scale = 1.0);

/// @brief How spring dampers act.
enum class DamperMode {
  /// On the rate of change of length (the paper's damper) in the symplectic and implicit
  /// solvers; the projective solver takes them isotropic, which keeps its step cheapest.
  AlongSpring,
  Isotropic,  ///< on the whole relative velocity, in every solver
  /// On the rate of change of length in every solver, the projective one too (the paper's
  /// equation 1 exactly; HybridOptions::paper()).
  AlongSpringEverywhere,
};

/// @brief The name model.json gives `mode` ("along-spring", "isotropic",
/// "along-spring-everywhere").
const char* damper_mode_name(DamperMode mode);
/// @brief The mode of a name damper_mode_name() gives.
/// @throws InputError naming `where` for any other
DamperMode parse_damper_mode(const std::string& name, const std::string& where);

/// @brief Point masses and the springs between them.
struct SpringModel {
  Eigen::VectorXd rest_positions;  ///< 3n rest positions (m), stacked x, y, z per point
  Eigen::VectorXd mass;            ///< n masses (kg)
  Eigen::VectorXd point_damping;   ///< n point dampers c_i (N s/m)
  std::vector<Spring> springs;
  DamperMode damper_mode = DamperMode::AlongSpring;
  std::array<FamilyParameters, kSpringFamilies> families{};  ///< nominal parameters per family
  int surface_points = 0;  ///< the first surface_points points are the surface mesh's vertices
  std::vector<Face> surface_faces;  ///< triangles over the surface points (for output and contact)
  int clusters = 0;  ///< number of spring clusters (springs' cluster ids are below it)
  /// Bulk modulus K (Pa) of the volume V the surface faces enclose: energy K/2 (V - V0)^2 / V0,
  /// the filled organ's resistance to a change of volume (0: none). Set by set_volume_modulus.
  double volume_modulus = 0;
  double rest_volume = 0;  ///< V0 (m^3), the faces' enclosed volume at the rest positions

  int num_points() const { return static_cast<int>(mass.size()); }
  /// @brief Number of springs of one family.
  int count(SpringFamily f) const;
};

/// @brief The box of the rest positions (m): of every point, or of the surface's points only
/// (`surface_only`). Zero where there are none.
void rest_bounds(const SpringModel& model, Vec3& lo, Vec3& hi, bool surface_only = false);

/// @brief Checks a model before it is simulated: finite, positive masses; non-negative finite
/// stiffness, damping and rest lengths; indices in range; stencils of 1 to 3 points; cluster ids
/// in range, with each clustered spring's rest vector as at the rest positions; a volume term's
/// modulus non-negative, over faces that enclose its V0 at rest.
/// @return an empty string when valid, else the first problem, naming the spring or point
std::string validate_model(const SpringModel& model);

/// @brief Like validate_model, throwing InputError(`name`, problem) when invalid.
void require_valid_model(const SpringModel& model, const std::string& name);

/// @brief Sets a family's nominal stiffness and damping; each of its springs keeps its own
/// share of them (a spring at half the nominal stiffness stays at half).
void set_family_parameters(SpringModel& model, SpringFamily family,
                           const FamilyParameters& parameters);
/// @brief Gives the model a volume term of bulk modulus `modulus` (Pa; 0 removes it), with V0
/// from its rest positions and surface faces.
void set_volume_modulus(SpringModel& model, double modulus);
/// @brief Multiplies a family's stiffness and damping (nominal and every spring's) by `factor`.
void scale_family(SpringModel& model, SpringFamily family, double factor);

}  // namespace medspring
