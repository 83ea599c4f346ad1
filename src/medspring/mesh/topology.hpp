#pragma once
/// @file topology.hpp
/// @brief Edges, one-rings and the topological checks a simulation mesh must pass.

#include <string>
#include <vector>

#include "medspring/mesh/tri_mesh.hpp"

namespace medspring {

/// @brief Edge and vertex adjacency of a triangle mesh, built once.
struct MeshTopology {
  /// Unique undirected edges, (a, b) with a < b. #E.
  std::vector<std::array<int, 2>> edges;
  /// Faces on each edge; for a 2-manifold at most two, -1 where missing. Edges on three or more
  /// faces are listed in nonmanifold_edges and keep their first two here. #E.
  std::vector<std::array<int, 2>> edge_faces;
  /// Indices into `edges` of edges with more than two faces.
  std::vector<int> nonmanifold_edges;
  /// Faces around each vertex. #V lists.
  std::vector<std::vector<int>> vertex_faces;
  /// Neighbouring vertices of each vertex: in counter-clockwise order around the outward normal
  /// where the vertex is manifold and interior, else in no particular order. #V lists.
  std::vector<std::vector<int>> one_ring;
  /// True where one_ring[v] is a single closed, ordered fan.
  std::vector<bool> ring_ordered;
};

/// @brief Builds the adjacency of `mesh`.
MeshTopology build_topology(const TriMesh& mesh);

/// @brief The topological facts a closed simulation surface must satisfy.
struct TopologyReport {
  int vertices = 0;
  int faces = 0;
  int edges = 0;
  int boundary_edges = 0;        ///< edges with one face: the mesh has holes
  int nonmanifold_edges = 0;     ///< edges with three or more faces
  int nonmanifold_vertices = 0;  ///< vertices whose faces do not form one fan
  int isolated_vertices = 0;     ///< vertices on no face
  int misoriented_edges = 0;     ///< interior edges whose two faces traverse them the same way
  int components = 0;            ///< connected components (by faces)
  int euler_characteristic = 0;  ///< V - E + F over used vertices
  int genus = -1;                ///< (2 C - chi) / 2 for a closed orientable manifold, else -1
  bool closed = false;           ///< no boundary edges
  bool manifold = false;         ///< every edge on <= 2 faces and every vertex a single fan
  bool oriented = false;         ///< consistently oriented
  bool outward = false;          ///< closed, oriented and positive enclosed volume

  /// @brief One-line summary of what fails, empty when closed, manifold, oriented and outward.
  std::string problems() const;
};

/// @brief Checks closedness, 2-manifoldness, orientation, outward normals and genus.
TopologyReport check_topology(const TriMesh& mesh);

/// @brief Number of vertices whose ring has exactly `valence` neighbours.
int count_valence(const MeshTopology& topo, int valence);

}  // namespace medspring
