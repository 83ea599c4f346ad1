#pragma once
/// @file repair.hpp
/// @brief Where a surface mesh fails to be a closed, oriented 2-manifold, and the repairs that
/// make the common defects of exported meshes (STL seams, small holes, stray faces) right.

#include <string>

#include "medspring/mesh/tri_mesh.hpp"

namespace medspring {

/// @brief The first place each kind of defect occurs, for messages a user can act on.
/// @return e.g. "12 boundary edges (not closed), the first between vertices 4 and 9 at
/// (10.0, -3.5, 22.1)"; empty when the mesh is closed, manifold, oriented and outward
std::string describe_surface_defects(const TriMesh& mesh);

/// @brief What repair_surface() changed.
struct RepairReport {
  int welded_vertices = 0;      ///< vertices merged into another at the same position
  int dropped_faces = 0;        ///< degenerate, duplicate or third-and-later faces on an edge
  int split_vertices = 0;       ///< vertices where several fans met, given one copy per fan
  int dropped_components = 0;   ///< pieces smaller than the largest, removed
  int flipped_faces = 0;        ///< faces turned to agree with their neighbours
  int filled_holes = 0;         ///< boundary loops closed by a fan around their centroid
  bool turned_outward = false;  ///< the whole surface was inside out

  /// @brief One line for the log; "nothing to repair" when nothing changed.
  std::string summary() const;
};

/// @brief Welds coincident vertices, drops degenerate and duplicate faces and those beyond two
/// on an edge, splits vertices where several fans meet, keeps the largest piece, orients the
/// faces consistently, closes holes and turns the surface outward.
/// The result is closed, manifold and oriented unless the input is not orientable.
RepairReport repair_surface(TriMesh& mesh);

}  // namespace medspring
