#pragma once
/// @file aabb_tree.hpp
/// @brief A bounding-volume hierarchy over a mesh's triangles: closest points and ray hits in
/// logarithmic time (projection onto a surface, spoke casting, nearest surface point).

#include <vector>

#include "medspring/mesh/tri_mesh.hpp"

namespace medspring {

/// @brief The closest point of a surface to a query.
struct ClosestPoint {
  Vec3 point = Vec3::Zero();  ///< position on the surface
  int face = -1;              ///< face it lies on
  double distance = 0;        ///< distance from the query
};

/// @brief A ray's first hit on the surface.
struct RayHit {
  bool hit = false;
  double t = 0;  ///< distance along the (unit) direction
  int face = -1;
  Vec3 point = Vec3::Zero();
};

/// @brief Static AABB tree over a triangle mesh. The mesh is copied, so the tree stays valid.
class AabbTree {
 public:
  explicit AabbTree(const TriMesh& mesh);
  /// @brief Closest point of the surface to `p`.
  ClosestPoint closest_point(const Vec3& p) const;
  /// @brief First intersection of the ray origin + t dir (t > t_min, dir need not be unit).
  RayHit first_hit(const Vec3& origin, const Vec3& dir, double t_min = 1e-9) const;
  const TriMesh& mesh() const { return m_mesh; }

 private:
  struct Node {
    Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();
    int left = -1, right = -1;  // children; -1 for a leaf
    int begin = 0, end = 0;     // range in m_order for a leaf
  };
  int build(int begin, int end, std::vector<Vec3>& centroids);
  TriMesh m_mesh;
  std::vector<Node> m_nodes;
  std::vector<int> m_order;  // face ids, grouped by leaf
};

/// @brief Closest point to `p` on triangle (a, b, c) (Ericson, Real-Time Collision
/// Detection, 5.1.5).
Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

}  // namespace medspring
