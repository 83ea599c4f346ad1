#pragma once
/// @file quality.hpp
/// @brief How even a mesh is: edge-length spread, valence, triangle angles.

#include "medspring/mesh/topology.hpp"

namespace medspring {

/// @brief Evenness statistics of a triangle mesh.
struct MeshQuality {
  double edge_mean = 0;           ///< mean edge length (mesh units)
  double edge_min = 0;            ///< shortest edge
  double edge_max = 0;            ///< longest edge
  double edge_cv = 0;             ///< std / mean of edge lengths
  double valence6_fraction = 0;   ///< share of vertices with exactly six neighbours
  int valence_min = 0;            ///< smallest valence
  int valence_max = 0;            ///< largest valence
  double min_angle_deg = 0;       ///< smallest triangle angle
  double mean_min_angle_deg = 0;  ///< mean over faces of each face's smallest angle
};

/// @brief Measures `mesh`.
MeshQuality measure_quality(const TriMesh& mesh);
/// @overload reuses an adjacency already built
MeshQuality measure_quality(const TriMesh& mesh, const MeshTopology& topo);

}  // namespace medspring
