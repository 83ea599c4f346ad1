#pragma once
/// @file quadratic_mesh.hpp
/// @brief Quadratic (10-node) tetrahedra on a linear mesh: a node at the midpoint of every
/// edge, so the elements keep straight edges and the linear mesh's shape.
///
/// Node order: the linear mesh's nodes first, in order (so its first surface_points nodes are
/// still the input surface's points), then one per edge. A tet's ten nodes are its corners,
/// then the midpoints of its edges 01, 12, 20, 03, 13, 23: CalculiX's and Abaqus's C3D10 order.

#include <array>
#include <vector>

#include "medspring/fem/tet_mesh.hpp"

namespace medspring {

/// @brief A 10-node tet: corners as Tet, then the edges' midpoints 01, 12, 20, 03, 13, 23.
using Tet10 = std::array<int, 10>;
/// @brief A 6-node boundary triangle: corners a, b, c, then the midpoints of ab, bc, ca.
using Face6 = std::array<int, 6>;

/// @brief The corners of each of a Tet10's edges, in its node order.
inline constexpr int kTet10Edges[6][2] = {{0, 1}, {1, 2}, {2, 0}, {0, 3}, {1, 3}, {2, 3}};

struct QuadraticTetMesh {
  TetMesh linear;               ///< the corners' mesh, whose nodes come first
  std::vector<Vec3> nodes;      ///< linear.nodes, then the edges' midpoints
  std::vector<Tet10> tets;      ///< one per linear tet, in the same order
  std::vector<Face6> boundary;  ///< one per linear boundary face, in the same order

  int num_nodes() const { return static_cast<int>(nodes.size()); }
  int num_tets() const { return static_cast<int>(tets.size()); }
};

/// @brief `linear` with a node at the midpoint of each of its edges.
/// @throws InputError(name, ...) for a mesh that fails validate_tet_mesh
QuadraticTetMesh quadratic_tet_mesh(const TetMesh& linear, const std::string& name);

/// @brief Each 6-node face split into four 3-node triangles at its midpoints (corner a's,
/// b's, c's and the middle one), wound as the face: the quadratic boundary as a triangle mesh.
std::vector<Face> split_quadratic_faces(const std::vector<Face6>& faces);

/// @brief The consistent nodal loads (N) of a traction linear over a triangle of area `area`
/// (m^2), from its values at the corners (Pa): on a 3-node triangle, A/12 (2 t_a + t_b + t_c)
/// at corner a; on a 6-node one, A/60 (2 t_a - t_b - t_c) at corner a and A/15 (2 t_a + 2 t_b
/// + t_c) at the midpoint of ab (the integrals of the shape functions times the traction).
std::array<Vec3, 3> linear_face_loads(double area, const std::array<Vec3, 3>& corner_traction);
std::array<Vec3, 6> quadratic_face_loads(double area, const std::array<Vec3, 3>& corner_traction);

}  // namespace medspring
