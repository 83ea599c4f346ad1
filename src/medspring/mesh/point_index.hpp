#pragma once
/// @file point_index.hpp
/// @brief Nearest-point queries over a fixed point set (a k-d tree, nanoflann's).

#include <memory>
#include <vector>

#include "medspring/core/types.hpp"

namespace medspring {

class PointIndex {
 public:
  /// @param points copied; queries refer to their positions in this list
  explicit PointIndex(std::vector<Vec3> points);
  ~PointIndex();
  PointIndex(PointIndex&&) noexcept;
  PointIndex& operator=(PointIndex&&) noexcept;

  /// @brief Index of the point nearest to `q` (ties: the lower index); -1 when empty.
  int nearest(const Vec3& q) const;
  /// @brief Indices of the k nearest points, nearest first.
  std::vector<int> nearest(const Vec3& q, int k) const;
  /// @brief Indices of the points within `radius` of `q`, nearest first.
  std::vector<int> within(const Vec3& q, double radius) const;
  const std::vector<Vec3>& points() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

}  // namespace medspring
