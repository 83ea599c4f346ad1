#pragma once
/// @file halfedge_mesh.hpp
/// @brief A mutable half-edge mesh for closed, oriented 2-manifolds: the local edits that
/// remeshing needs (split, collapse, flip), each keeping the surface closed and manifold.

#include <vector>

#include "medspring/mesh/tri_mesh.hpp"

namespace medspring {

/// @brief Half-edge connectivity over a closed, oriented, 2-manifold triangle mesh.
///
/// Edge e owns half-edges 2e and 2e + 1 (twins). Deleted elements stay in the arrays, marked
/// dead, until to_mesh() compacts them.
class HalfEdgeMesh {
 public:
  /// @brief Builds from a closed, oriented, 2-manifold mesh.
  /// @throws InputError("mesh", ...) when the mesh is open, non-manifold or inconsistently oriented
  explicit HalfEdgeMesh(const TriMesh& mesh);

  /// @brief Compacts live vertices and faces into a TriMesh. `vertex_map`, if given, receives
  /// for each new vertex the id it had here.
  TriMesh to_mesh(std::vector<int>* vertex_map = nullptr) const;

  int num_vertex_slots() const { return static_cast<int>(m_pos.size()); }
  int num_edge_slots() const { return static_cast<int>(m_to.size() / 2); }
  bool vertex_alive(int v) const { return m_out[v] >= 0; }
  bool edge_alive(int e) const { return m_to[2 * e] >= 0; }

  Vec3& position(int v) { return m_pos[v]; }
  const Vec3& position(int v) const { return m_pos[v]; }

  int to(int h) const { return m_to[h]; }
  int from(int h) const { return m_to[h ^ 1]; }
  int next(int h) const { return m_next[h]; }
  int prev(int h) const { return m_next[m_next[h]]; }
  int twin(int h) const { return h ^ 1; }
  int face(int h) const { return m_face[h]; }
  int out(int v) const { return m_out[v]; }
  double edge_length(int e) const { return (m_pos[m_to[2 * e]] - m_pos[m_to[2 * e + 1]]).norm(); }
  /// @brief Number of neighbours of v.
  int valence(int v) const;
  /// @brief Neighbours of v, counter-clockwise around the outward normal.
  void one_ring(int v, std::vector<int>& ring) const;
  /// @brief Unit normal of the face of half-edge h (zero if degenerate).
  Vec3 face_normal_of(int h) const;
  /// @brief Area-weighted unit vertex normal.
  Vec3 vertex_normal(int v) const;
  /// @brief The half-edge a -> b, or -1.
  int find_halfedge(int a, int b) const;

  /// @brief Splits edge e at its midpoint (or at `p`); returns the new vertex.
  int split(int e);
  int split(int e, const Vec3& p);
  /// @brief True when collapsing half-edge h (from(h) into to(h)) keeps the mesh manifold:
  /// the link condition, and neither opposite vertex left with fewer than three neighbours.
  bool can_collapse(int h) const;
  /// @brief Collapses half-edge h: from(h) is removed and its faces join to(h), which moves to
  /// `p`. Call can_collapse first.
  void collapse(int h, const Vec3& p);
  /// @brief True when flipping edge e keeps the mesh manifold (no duplicate edge, valences >= 3).
  bool can_flip(int e) const;
  /// @brief Replaces edge e by the other diagonal of its two faces.
  void flip(int e);

 private:
  std::vector<Vec3> m_pos;
  std::vector<int> m_to, m_next, m_face;  // per half-edge; m_to < 0 marks a dead edge
  std::vector<int> m_out;                 // per vertex: an outgoing half-edge, -1 if dead
  std::vector<int> m_fh;                  // per face: a half-edge, -1 if dead
  int new_edge();
  void set_face(int f, int h0, int h1, int h2);
};

}  // namespace medspring
