#pragma once
/// @file self_contact.hpp
/// @brief A surface that may not pass through itself: a barrier between each of its points and
/// the triangles of the same surface that are not its neighbours (no corner within two rings
/// of it), felt within a thin skin.
///
/// The barrier is IPC's (Li et al. 2020): b(d) = -k (d - skin)^2 ln(d / skin) for a point at
/// distance d < skin from a triangle (its closest point q), zero beyond, infinite at contact,
/// smooth (C2) where it starts. Its gradient, with q's barycentric weights held, is exact (the
/// distance's gradient is the unit vector from q to the point wherever q is unique); its
/// Hessian is the differences of that gradient (q's move and the face's turning included),
/// and its convex part, by the eigenvalues of each pair's 12 x 12 block, goes to a projected
/// tangent. The pairs within a search distance are found at
/// each Newton iteration, and a step is cut short so that no point can reach a triangle within
/// it (the distance to a triangle moves at most by the point's and the corners' moves, and a
/// pair beyond the search distance cannot close it in one step): the surface never passes
/// through itself, which a barrier alone would not ensure (a long step can jump across). The
/// skin is half the smallest gap of the surface at rest (so nothing is pressed at rest), at
/// most a tenth of its mean edge.

#include <Eigen/Sparse>
#include <vector>

#include "medspring/core/types.hpp"

namespace medspring {

/// @brief The surface that may not pass through itself (StaticLoads::self_contact).
struct SelfContactSurface {
  std::vector<Face> faces;  ///< its triangles, counter-clockwise seen from outside; empty: none
};

class SelfContact {
 public:
  /// @param rest  every point's rest position (3n): the skin comes from the rest gaps
  /// @param stiffness  the barrier's k (N/m)
  SelfContact(const SelfContactSurface& surface, const Eigen::VectorXd& rest, double stiffness);
  /// @brief The pairs within the search distance at state x.
  void find_pairs(const Eigen::VectorXd& x);
  /// @brief The barrier's energy over the pairs; +infinity where one touches.
  double energy(const Eigen::VectorXd& x) const;
  /// @brief Adds the gradient to g and (where given) the Hessian's blocks of the pairs pressed:
  /// each pair's convex part to `h`, the rest to `transverse`.
  /// @return the pairs pressed (d < skin)
  int add(const Eigen::VectorXd& x, Eigen::VectorXd& g, std::vector<Eigen::Triplet<double>>* h,
          std::vector<Eigen::Triplet<double>>* transverse) const;
  /// @brief The largest share (at most 1) of the step dx (3n) from x that no point can take
  /// into a triangle: 0.9 of the room the pairs found at x leave.
  double safe_step(const Eigen::VectorXd& x, const Eigen::VectorXd& dx) const;
  double skin() const { return m_skin; }
  int pairs() const { return static_cast<int>(m_pairs.size()); }

 private:
  struct Pair {
    int point, face;
  };
  struct Touch {
    std::array<double, 3> w{};  // the closest point's barycentric weights on the face
    Vec3 r = Vec3::Zero();      // the point less its closest point
  };
  Touch touch(const Eigen::VectorXd& x, const Pair& pair) const;
  std::vector<Pair> candidates(const Eigen::VectorXd& x) const;

  std::vector<Face> m_faces;
  std::vector<int> m_points;             // the surface's points
  std::vector<std::vector<int>> m_near;  // per point: the points within two rings, sorted
  double m_k = 0, m_skin = 0, m_search = 0;
  std::vector<Pair> m_pairs;
};

}  // namespace medspring
