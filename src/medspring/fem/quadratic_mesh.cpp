#include "medspring/fem/quadratic_mesh.hpp"

#include <algorithm>
#include <cstdint>
#include <unordered_map>

#include "medspring/core/error.hpp"

namespace medspring {

QuadraticTetMesh quadratic_tet_mesh(const TetMesh& linear, const std::string& name) {
  const std::string problem = validate_tet_mesh(linear);
  if (!problem.empty()) throw InputError(name, "is not a usable tetrahedral mesh: " + problem);
  QuadraticTetMesh q;
  q.linear = linear;
  q.nodes = linear.nodes;
  std::unordered_map<std::uint64_t, int> midpoint;
  midpoint.reserve(linear.tets.size() * 2);
  const auto mid = [&](int a, int b) {
    const auto [lo, hi] = std::minmax(a, b);
    const std::uint64_t key =
        (static_cast<std::uint64_t>(lo) << 32) | static_cast<std::uint32_t>(hi);
    const auto [it, fresh] = midpoint.emplace(key, q.num_nodes());
    if (fresh) q.nodes.push_back(0.5 * (linear.nodes[a] + linear.nodes[b]));
    return it->second;
  };
  q.tets.reserve(linear.tets.size());
  for (const Tet& t : linear.tets) {
    Tet10 e{};
    for (int k = 0; k < 4; ++k) e[k] = t[k];
    for (int k = 0; k < 6; ++k) e[4 + k] = mid(t[kTet10Edges[k][0]], t[kTet10Edges[k][1]]);
    q.tets.push_back(e);
  }
  q.boundary.reserve(linear.boundary.size());
  for (const Face& f : linear.boundary)
    q.boundary.push_back({f[0], f[1], f[2], mid(f[0], f[1]), mid(f[1], f[2]), mid(f[2], f[0])});
  return q;
}

std::vector<Face> split_quadratic_faces(const std::vector<Face6>& faces) {
  std::vector<Face> out;
  out.reserve(4 * faces.size());
  for (const Face6& f : faces) {
    out.push_back({f[0], f[3], f[5]});
    out.push_back({f[3], f[1], f[4]});
    out.push_back({f[5], f[4], f[2]});
    out.push_back({f[3], f[4], f[5]});
  }
  return out;
}

std::array<Vec3, 3> linear_face_loads(double area, const std::array<Vec3, 3>& t) {
  std::array<Vec3, 3> f;
  for (int k = 0; k < 3; ++k) f[k] = area / 12 * (2 * t[k] + t[(k + 1) % 3] + t[(k + 2) % 3]);
  return f;
}

std::array<Vec3, 6> quadratic_face_loads(double area, const std::array<Vec3, 3>& t) {
  std::array<Vec3, 6> f;
  for (int k = 0; k < 3; ++k) {
    const Vec3 &a = t[k], &b = t[(k + 1) % 3], &c = t[(k + 2) % 3];
    f[k] = area / 60 * (2 * a - b - c);
    f[3 + k] = area / 15 * (2 * a + 2 * b + c);  // the midpoint of corners k and k + 1
  }
  return f;
}

}  // namespace medspring
