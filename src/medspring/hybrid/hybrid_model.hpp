#pragma once
/// @file hybrid_model.hpp
/// @brief The paper's hybrid model (section 2.4): the surface mass-spring system plus the
/// medial atoms as mass points, tied to each other along the skeleton and to the surface by
/// their spokes.
///
/// Each spoke is replaced by a spring from its atom to the surface point nearest its implied
/// boundary C (a k-d tree query); a spoke whose surface point is already taken is dropped, as
/// the paper says, so every surface point has at most one spoke. Consecutive atoms along the
/// skeleton are joined by skeleton springs. Interior springs carry dampers and are far stiffer
/// than the surface's; the atoms also get return springs, like the surface points, so the
/// whole organ is held in place by its surroundings.
///
/// Beyond the paper (all on by default; HybridOptions::paper() turns them off to get its model
/// exactly):
///   - ties_per_point: every surface point is tied to this many atoms, its nearest ones (a
///     point with a paper spoke keeps it and gets the rest). The paper's kidney had 458 points
///     for 432 spokes; a finer surface has most points untied, free to dent inward. And one
///     spoke resists motion only along itself: a point on a spoke perpendicular to the
///     skeleton swings along the skeleton freely. Two ties to atoms along the skeleton make a
///     triangle with the skeleton edge that holds the point in both directions.
///   - skeleton_bending: each atom is tied to the midpoint of each pair of its skeleton
///     neighbours (the surface's angular springs, on the skeleton), so the skeleton does not
///     fold at its joints.
///   - volume_modulus: the interior fills the organ, so the model resists a change of the
///     volume its surface encloses, as nearly incompressible tissue does (a pressure term, as
///     in Bullet's soft bodies). Springs alone cannot: under a large push the hybrid lost 4-8%
///     of its volume where a finite-element solid of the same organ (nu 0.45) lost 0.5%.
///   - oriented_ties: each atom's spokes form a cluster (spring_model.hpp): they keep their
///     directions as well as their lengths, turning together with the atom's best-fit
///     rotation. Spokes that keep only their lengths let the surface swing about the atoms: a
///     large push slides the cap of the organ around its end atom and turns it inside out,
///     while every spoke keeps its length.
///   - atom_return_springs: the atoms are held in place like the surface points.
///   - the projective solver's isotropic dampers (DamperMode::AlongSpring): the paper's dampers
///     act along each spring (DamperMode::AlongSpringEverywhere), which the projective solver
///     keeps at some cost (docs/simulation.md).

#include <nlohmann/json.hpp>

#include "medspring/medial/medial_rep.hpp"
#include "medspring/model/surface_model.hpp"

namespace medspring {

/// @brief Settings of build_hybrid_model().
struct HybridOptions {
  SurfaceModelOptions surface;              ///< the surface part (its total mass is the organ's)
  FamilyParameters skeleton{40000.0, 1.0};  ///< atom to atom along the skeleton (and its bending)
  FamilyParameters ties{20000.0, 1.0};      ///< atom to a surface point
  double interior_mass_fraction = 0.3;      ///< share of the organ's mass on the atoms (by r^2)
  bool atom_return_springs = true;          ///< atoms get return springs of the surface's stiffness
  int ties_per_point = 2;  ///< atoms each surface point is tied to (0: the paper's spokes only)
  bool skeleton_bending = true;  ///< angular springs along the skeleton
  bool oriented_ties = true;     ///< each atom's spokes turn as one cluster
  /// Bulk modulus (Pa) of the volume the surface encloses (spring_model.hpp; 0: none). The
  /// default is soft tissue's K = E / (3 (1 - 2 nu)) at E 5 kPa, nu 0.45.
  double volume_modulus = 5e3 / (3 * (1 - 2 * 0.45));

  /// @brief The paper's model exactly: spokes only where the paper puts them (ties_per_point
  /// 0), ties that keep only their lengths, no skeleton bending, no volume term, no return
  /// springs on the atoms, and every damper along its spring in every solver (equation 1).
  /// The surface's and the interior's parameters are the defaults'.
  static HybridOptions paper();
};

/// @brief What the builder made.
struct HybridReport {
  int surface_points = 0, atoms = 0;
  int spokes = 0, spokes_kept = 0;
  int spokes_dropped_taken = 0;   ///< their surface point already had a spoke
  int spokes_dropped_missed = 0;  ///< the spoke's cast found no boundary
  int fill_in_ties = 0;           ///< ties added beyond the paper's spokes (ties_per_point)
  double tied_fraction = 0;       ///< surface points tied to an atom
  double mean_tie_gap_mm = 0,
         max_tie_gap_mm = 0;  ///< a spoke's implied boundary to the surface point it is tied to
  double volume_modulus_pa = 0, rest_volume_ml = 0;  ///< the volume term (0: none)
  std::array<int, kSpringFamilies> springs{};        ///< by family
  nlohmann::json to_json() const;
};

/// @brief The hybrid model of `surface` (LPS mm, closed manifold) with the atoms and spokes of
/// `medial` (LPS mm). Points: the surface's vertices first, then one per atom.
/// @throws InputError for a surface that is not a closed manifold, an empty medial
/// representation, an atom edge that indexes no atom, or invalid parameters
SpringModel build_hybrid_model(const TriMesh& surface, const MedialRep& medial,
                               const HybridOptions& options, HybridReport* report = nullptr);

}  // namespace medspring
