#pragma once
/// @file icosphere.hpp
/// @brief Geodesic spheres: the balloon's starting mesh and a test shape.

#include "medspring/mesh/tri_mesh.hpp"

namespace medspring {

/// @brief A geodesic icosphere: an icosahedron split `subdivisions` times (each triangle into
/// four) with vertices projected onto the sphere.
///
/// Every vertex has six neighbours except the twelve of the icosahedron, which have five:
/// the topology the spring model assumes. Vertices: 10 * 4^s + 2.
/// @param subdivisions 0 gives the icosahedron (12 vertices); 3 gives 642
/// @param radius sphere radius
/// @param center sphere centre
TriMesh make_icosphere(int subdivisions, double radius = 1.0, const Vec3& center = Vec3::Zero());

/// @brief Smallest subdivision level whose mean edge length is at most `edge_length`.
int icosphere_level_for_edge(double radius, double edge_length, int max_level = 7);

}  // namespace medspring
