#pragma once
/// @file remesh.hpp
/// @brief Isotropic remeshing (Botsch & Kobbelt 2004): even edge lengths, valence six.
///
/// The balloon runs this while it grows so that its vertices do not crowd at the poles, the
/// flaw the paper points out in its own conclusion.

#include <functional>

#include "medspring/mesh/tri_mesh.hpp"

namespace medspring {

/// @brief Settings of remesh_isotropic().
struct RemeshOptions {
  double target_edge = 1.0;           ///< target edge length L (mesh units)
  double split_above = 4.0 / 3.0;     ///< split edges longer than this times L
  double collapse_below = 4.0 / 5.0;  ///< collapse edges shorter than this times L
  int rounds = 3;                     ///< split/collapse/flip/relax rounds
  double relax_weight = 0.5;          ///< step of tangential relaxation toward the ring centroid
  double max_normal_turn_deg = 45;  ///< refuse collapses and flips that turn a face more than this
  /// Optional projection back onto a reference surface after each relaxation (identity if empty).
  std::function<Vec3(const Vec3&)> project;
};

/// @brief What remesh_isotropic() did.
struct RemeshStats {
  int splits = 0;
  int collapses = 0;
  int flips = 0;
};

/// @brief Remeshes a closed, oriented 2-manifold towards edge length L and valence 6.
/// The result stays closed, manifold and oriented.
/// @throws InputError("mesh", ...) if the input is not a closed oriented 2-manifold
RemeshStats remesh_isotropic(TriMesh& mesh, const RemeshOptions& options);

/// @brief Resamples a closed surface to about `vertices` vertices, evenly, staying on it
/// (every vertex is projected back onto the original surface after each round).
/// @throws InputError("mesh", ...) if the input is not a closed oriented 2-manifold
RemeshStats resample_to_vertex_count(TriMesh& mesh, int vertices, int rounds = 12);

/// @brief Edge length that gives about `vertices` vertices on a closed genus-0 surface of this
/// area.
double edge_for_vertex_count(double area, int vertices);

/// @brief One pass of tangential (in-plane) Laplacian relaxation of every vertex.
void relax_tangential(TriMesh& mesh, double weight);

/// @brief Moves the vertices of faces that pass through each other (and their neighbours)
/// halfway to the centroid of their one-ring, pass after pass, until no face crosses another
/// or `passes` are spent: a fold in a narrow crevice opens out, the rest of the mesh stays.
/// @return the intersecting face pairs left (0: untangled)
int untangle_self_intersections(TriMesh& mesh, int passes);

}  // namespace medspring
