#pragma once
/// @file medial_rep.hpp
/// @brief The paper's simplified medial representation (section 2.3, equation 2): atoms on the
/// skeleton, each shooting spokes to the boundary.
///
/// An atom B with skeleton direction BA shoots S spokes at angle theta to BA, evenly rotated
/// about it; the first lies in the plane of BA and a reference vector V, which is carried along
/// each branch by parallel transport (rotation-minimising, so spokes do not twist from atom to
/// atom). Spoke k's implied boundary is C = x + R_{V,AB}(theta) AB r_k / |AB|, with r_k that
/// spoke's own length, found by casting it to the boundary.

#include <optional>
#include <string>
#include <vector>

#include "medspring/medial/skeleton.hpp"
#include "medspring/mesh/tri_mesh.hpp"

namespace medspring {

/// @brief One spoke: from its atom along `direction` for `length` mm to `boundary`.
struct Spoke {
  Vec3 direction = Vec3::Zero();  ///< unit
  double length = 0;              ///< r (mm)
  Vec3 boundary = Vec3::Zero();   ///< implied boundary point C (LPS mm)
  bool cap = false;               ///< one of the extra spokes fanning toward a pole
  bool hit = true;  ///< the cast found the boundary (false: length is the atom's radius)
};

/// @brief Where an atom sits on the skeleton graph.
enum class AtomKind { End, Junction, Interior };

/// @brief A medial atom.
struct MedialAtom {
  Vec3 position = Vec3::Zero();    ///< LPS mm
  double radius = 0;               ///< distance to the boundary (mm)
  Vec3 direction = Vec3::UnitX();  ///< unit skeleton direction (along its branch)
  Vec3 reference = Vec3::UnitY();  ///< unit V, perpendicular to direction, parallel-transported
  int branch = -1;                 ///< skeleton branch it lies on (a junction: its longest branch)
  double arc_mm = 0;               ///< arc length from that branch's start
  AtomKind kind = AtomKind::Interior;
  std::vector<Spoke> spokes;
};

/// @brief Settings of build_medial().
struct MedialOptions {
  int atoms = 24;           ///< atoms in total, ends and junctions included (paper: 24)
  int spokes = 18;          ///< spokes per atom (paper: 18)
  double theta_deg = 90;    ///< angle between spoke and skeleton direction (paper: 90)
  bool cap_spokes = false;  ///< add spokes at end atoms fanning toward the poles (30 and 60
                            ///< degrees from the axis, and along it)
  SkeletonOptions skeleton;
};

/// @brief Atoms, their spokes, the skeleton they came from.
struct MedialRep {
  SkeletonGraph skeleton;
  std::vector<MedialAtom> atoms;
  std::vector<std::array<int, 2>> atom_edges;  ///< consecutive atoms along the skeleton
  SkeletonReport report;
};

/// @brief How well atoms and spokes fit the organ.
struct MedialMetrics {
  int atoms = 0, spokes = 0, cap_spokes = 0, missed_spokes = 0;
  double min_clearance_mm =
      0;  ///< smallest distance from an atom to the boundary (> 0: all inside)
  double max_spoke_gap_mm = 0;  ///< farthest spoke end from the surface
  double mean_spoke_gap_mm = 0;
  double coverage = 0;  ///< share of surface vertices within one mean edge of a spoke end
  double coverage_without_caps = 0;
};

/// @brief The most spokes an atom may shoot: one every two degrees about its axis, finer than
/// any surface mesh around an atom resolves (each spoke ties one surface point).
constexpr int kMostSpokes = 180;

/// @brief Checks the settings: atoms >= 2, spokes 3 to kMostSpokes, theta in (0, 180), a prune
/// ratio >= 0 and a cover scale > 0.
/// @throws InputError naming the flag
void validate_medial_options(const MedialOptions& options);

/// @brief The most atoms a skeleton holds: one at each end and junction, and interior atoms no
/// closer than one step of the grid it was found on (`grid_mm`), finer than which atoms are not
/// distinct points of it.
int max_atoms(const SkeletonGraph& skeleton, double grid_mm);

/// @brief Skeleton, atoms and spokes of `mask` (one component). Spokes are cast to `surface`
/// when given (LPS mm), else to the mask's boundary (the zero level of its signed distance).
/// @throws InputError for bad settings, an empty mask, a ball-shaped organ (its skeleton is a
/// point), or more atoms than the skeleton holds (max_atoms())
MedialRep build_medial(const Mask& mask, const TriMesh* surface, const MedialOptions& options);

/// @brief Clearance (signed by `mask`: negative for an atom outside it), spoke gaps to
/// `surface`, and the surface's coverage by spoke ends.
MedialMetrics measure_medial(const MedialRep& rep, const Mask& mask, const TriMesh& surface);

/// @brief Spoke directions of an atom: S at theta from `direction`, the first in the plane of
/// `direction` and `reference`, evenly rotated about `direction`.
std::vector<Vec3> spoke_directions(const Vec3& direction, const Vec3& reference, int spokes,
                                   double theta_deg);

}  // namespace medspring
