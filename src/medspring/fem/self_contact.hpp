#pragma once
/// @file self_contact.hpp
/// @brief A surface that may not pass through itself: a barrier between each of its points and
/// each of its triangles that the point is not a corner of, and between each two of its edges
/// that share no end (IPC's pairs: a surface cannot cross itself without one of them meeting),
/// felt within a thin skin.
///
/// The barrier is IPC's (Li et al. 2020): b(d) = -k (d - skin)^2 ln(d / skin) for a pair at
/// distance d < skin (between their closest points), zero beyond, infinite at contact, smooth
/// (C2) where it starts. Its gradient, with the closest points' parameters held, is exact (the
/// distance's gradient is the unit vector between them wherever they are unique); its
/// Hessian is the differences of that gradient (the closest points' moves and the face's
/// turning included), and its convex part, by the eigenvalues of each pair's 12 x 12 block,
/// goes to a projected tangent. A barrier alone does not keep a surface whole (a long step can
/// jump across), so a Newton step is cut short where a pair within three edges would meet in
/// it (a pair's distance moves no faster than one side's points relative to the other's), and
/// a step after which two triangles cross is not taken (the solver's line search). The skin is
/// half the smallest gap of the surface at rest (so nothing is pressed at rest), at most a
/// tenth of its mean edge.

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
  /// @brief The pairs within three mean edges of each other at x.
  void find_pairs(const Eigen::VectorXd& x);
  /// @brief Whether two of the surface's triangles cross at x (a non-finite x: true).
  bool crosses(const Eigen::VectorXd& x) const;
  /// @brief The barrier's energy over the pairs; +infinity where one touches.
  double energy(const Eigen::VectorXd& x) const;
  /// @brief Adds the gradient to g and (where given) the Hessian's blocks of the pairs pressed:
  /// each pair's convex part to `h`, the rest to `transverse`.
  /// @return the pairs pressed (d < skin)
  int add(const Eigen::VectorXd& x, Eigen::VectorXd& g, std::vector<Eigen::Triplet<double>>* h,
          std::vector<Eigen::Triplet<double>>* transverse) const;
  /// @brief The largest share (at most 1) of the step dx (3n) from x that takes no pair found
  /// at x into contact: 0.9 of the room their distances leave.
  double safe_step(const Eigen::VectorXd& x, const Eigen::VectorXd& dx) const;
  double skin() const { return m_skin; }
  int pairs() const { return static_cast<int>(m_pairs.size()); }

 private:
  using Edge = std::array<int, 2>;
  struct Pair {
    bool edges;  // two edges (a, b), or a point a and a face b
    int a, b;
  };
  std::array<int, 4> nodes(const Pair& pair) const;
  double distance(const Eigen::VectorXd& x, const Pair& pair) const;
  std::vector<Pair> candidates(const Eigen::VectorXd& x, const Eigen::VectorXd& dx,
                               double grow) const;

  std::vector<Face> m_faces;
  std::vector<Edge> m_edges;
  std::vector<int> m_points;  // the surface's points
  double m_k = 0, m_skin = 0, m_cell = 0, m_search = 0;
  std::vector<Pair> m_pairs;
};

}  // namespace medspring
