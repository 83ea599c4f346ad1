#pragma once
/// @file self_intersection.hpp
/// @brief Finds triangles of a mesh that pass through each other.

#include <utility>
#include <vector>

#include "medspring/mesh/tri_mesh.hpp"

namespace medspring {

/// @brief Pairs of faces (f, g), f < g, that intersect other than along the edges and vertices
/// they share.
///
/// Faces with no common vertex intersect when an edge of one crosses the other. Faces sharing
/// one vertex intersect when they cross away from it (in one plane: when their angles there
/// overlap); faces sharing an edge only when folded flat onto each other, to within a quarter
/// of a degree (a fin). Exactly coplanar overlaps of unrelated faces are not detected.
/// A uniform grid keeps the search near linear in the number of faces.
/// @param max_pairs stop after this many (negative: find all)
std::vector<std::pair<int, int>> find_self_intersections(const TriMesh& mesh, int max_pairs = -1);

/// @brief Number of intersecting face pairs.
inline int count_self_intersections(const TriMesh& mesh) {
  return static_cast<int>(find_self_intersections(mesh).size());
}

/// @brief True when segment [p, q] crosses triangle (a, b, c); the hit's parameter on the
/// segment is written to `t` (0 at p).
bool segment_hits_triangle(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b,
                           const Vec3& c, double* t = nullptr);

}  // namespace medspring
