#pragma once
/// @file bullet_peer.hpp
/// @brief The same surface as a Bullet soft body, for timing against a peer engine.
/// Bullet's headers stay inside bullet_peer.cpp.

#include <memory>
#include <string>

#include "medspring/mesh/tri_mesh.hpp"

namespace medspring::bench {

/// @brief A btSoftBody made from a triangle mesh (millimetres, as Bullet's pose matching
/// needs): links on the edges plus bending links between each vertex's opposite neighbours
/// (what generateBendingConstraints(2) would add, built directly: Bullet's own routine grows
/// with the square of the node count), pose matching and return forces to the rest positions
/// (medspring's return springs, applied as forces each step), `iterations`
/// position iterations, fixed step `dt`.
class BulletSoftBody {
 public:
  BulletSoftBody(const TriMesh& mesh_mm, int iterations, double dt);
  ~BulletSoftBody();
  /// @brief Pushes nodes within `radius_mm` of `center_mm` with `force_n` in all (N) at the
  /// press's peak (press_factor(), solver_bench.hpp).
  void set_push(const Vec3& center_mm, double radius_mm, const Vec3& force_n);
  void step();
  int links() const;
  /// @brief Its settings in one line: iterations, stiffnesses, damping, pose matching, mass, step.
  std::string settings() const;
  /// @brief How far the pushed pole's nearest node has moved (mm).
  double pole_displacement_mm() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m;
};

}  // namespace medspring::bench
