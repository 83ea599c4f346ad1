#pragma once
/// @file surface_model.hpp
/// @brief The surface mass-spring system of the paper's section 2.2 and equation 1, built from
/// a closed triangle mesh.

#include "medspring/mesh/tri_mesh.hpp"
#include "medspring/model/spring_model.hpp"

namespace medspring {

/// @brief Settings of build_surface_model(). Defaults give a soft, kidney-sized organ.
struct SurfaceModelOptions {
  double total_mass_kg = 0.15;                ///< organ mass (a kidney: about 150 g)
  bool mass_from_area = true;                 ///< lump mass by vertex area; false: equal masses
  double point_damping_per_s = 2.0;           ///< point damper c_i = this x m_i (mass-proportional)
  FamilyParameters structural{40.0, 0.02};    ///< springs on mesh edges
  FamilyParameters angular{20.0, 0.01};       ///< vertex to midpoint of opposite neighbours
  FamilyParameters return_springs{4.0, 0.0};  ///< zero-length springs to the rest position
  double mesh_units_to_m = 1e-3;              ///< mesh coordinates are millimetres
  DamperMode damper_mode = DamperMode::AlongSpring;  ///< how the springs' dampers act
};

/// @brief Builds the surface model: a point per vertex, structural springs on the edges,
/// angular springs (for each vertex A and each pair P, Q of opposite neighbours in its ring:
/// pair k with k + n/2; at odd valence every k with k + (n-1)/2, each at half stiffness),
/// and return springs to each point's rest position. Rest lengths are as built.
/// @throws InputError("mesh", ...) if the mesh is not closed and manifold, or parameters are
/// invalid
SpringModel build_surface_model(const TriMesh& mesh, const SurfaceModelOptions& options = {});

/// @brief The model's surface as a mesh in millimetres (points at `x`, 3n metres).
TriMesh surface_mesh_mm(const SpringModel& model, const Eigen::VectorXd& x);

}  // namespace medspring
