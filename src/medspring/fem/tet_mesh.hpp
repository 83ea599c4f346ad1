#pragma once
/// @file tet_mesh.hpp
/// @brief Tetrahedral meshes for the finite-element reference: the mesh, its quality, a
/// structured box for analytic tests, and TetGen's constrained Delaunay mesh of a closed surface.
///
/// TetGen (Si 2015) runs as the Debian program `tetgen`, in its own process on files in a
/// temporary folder: nothing of it is linked (it is AGPL), and a crash of it is a message here.
/// The input surface's points stay the mesh's first nodes, in order, so a surface model and the
/// finite-element mesh of its surface share those points and can be compared point by point.

#include <array>
#include <string>
#include <vector>

#include "medspring/core/types.hpp"

namespace medspring {

/// @brief Four node indices, positively oriented: det[x1 - x0, x2 - x0, x3 - x0] > 0.
using Tet = std::array<int, 4>;

/// @brief A tetrahedral mesh. Units as the caller's (metres in the simulation).
struct TetMesh {
  std::vector<Vec3> nodes;
  std::vector<Tet> tets;
  std::vector<Face> boundary;  ///< faces of exactly one tet, counter-clockwise seen from outside
  int surface_points = 0;      ///< the first surface_points nodes are the input surface's points

  int num_nodes() const { return static_cast<int>(nodes.size()); }
  int num_tets() const { return static_cast<int>(tets.size()); }
};

/// @brief Signed volume of tet t (positive when oriented as Tet says).
double tet_volume(const TetMesh& mesh, int t);

/// @brief Shape measures over all tets.
struct TetQuality {
  int tets = 0;
  double volume = 0;           ///< total
  double min_volume = 0;       ///< smallest signed tet volume (> 0 when none is inverted)
  double max_radius_edge = 0;  ///< circumradius over shortest edge (regular: 0.612)
  double min_dihedral_deg = 0, max_dihedral_deg = 0;
  double mean_edge = 0;  ///< mean edge length
};
TetQuality tet_quality(const TetMesh& mesh);

/// @brief The faces that belong to exactly one tet, oriented outward.
std::vector<Face> boundary_faces(const std::vector<Tet>& tets, int num_nodes);

/// @brief Checks indices in range, every tet positively oriented with non-zero volume, and the
/// boundary a closed manifold surface.
/// @return an empty string when valid, else the first problem, naming the tet or face
std::string validate_tet_mesh(const TetMesh& mesh);

/// @brief The box [lo, hi] split into cells.x * cells.y * cells.z cubes, each cut into six tets
/// around its main diagonal (Kuhn's subdivision, conforming across cells). Nodes are numbered
/// x fastest, then y, then z: node (i, j, k) is i + (cells.x + 1) * (j + (cells.y + 1) * k).
/// surface_points is 0 (no input surface).
TetMesh box_tet_mesh(const Vec3& lo, const Vec3& hi, const Vec3i& cells);

/// @brief TetGen's settings (its -q and -a switches).
struct TetgenOptions {
  double max_radius_edge = 1.5;  ///< radius-edge ratio bound (TetGen: > 1.1 terminates)
  double min_dihedral_deg = 12;  ///< dihedral angle bound
  double max_volume = 0;         ///< largest tet volume (caller's units cubed); <= 0: none
  bool split_boundary = true;    ///< may add points on the surface's triangles (refines them in
                                 ///< their planes, so the shape stays the same); false: -Y
  double timeout_s = 300;        ///< TetGen is killed after this long
};

/// @brief The constrained Delaunay tetrahedral mesh of the closed surface (points, faces),
/// with quality bounds. The first points.size() nodes are `points` in order.
/// @throws InputError(name, ...) when the surface is not a closed manifold, TetGen is missing
/// (naming the Debian package), fails, times out, or its output does not fit the input
TetMesh tetrahedralize(const std::vector<Vec3>& points, const std::vector<Face>& faces,
                       const TetgenOptions& options, const std::string& name);

/// @brief Writes the mesh as legacy VTK unstructured grid (ParaView), with optional per-node
/// vectors (displacements, named `vector_name`), to a temporary name renamed into place.
/// @throws InputError(path, ...) when it cannot be written
void write_tet_vtk(const std::string& path, const TetMesh& mesh,
                   const std::vector<Vec3>* node_vectors = nullptr,
                   const std::string& vector_name = "displacement");

}  // namespace medspring
