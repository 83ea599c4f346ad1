#include "medspring/mesh/point_index.hpp"

#include <algorithm>
#include <nanoflann.hpp>

namespace medspring {

namespace {

struct Cloud {
  std::vector<Vec3> points;
  size_t kdtree_get_point_count() const { return points.size(); }
  double kdtree_get_pt(size_t i, size_t dim) const { return points[i][static_cast<int>(dim)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Cloud>, Cloud,
                                                 3, size_t>;

}  // namespace

struct PointIndex::Impl {
  Cloud cloud;
  std::unique_ptr<Tree> tree;
};

PointIndex::PointIndex(std::vector<Vec3> points) : m_impl(std::make_unique<Impl>()) {
  m_impl->cloud.points = std::move(points);
  m_impl->tree =
      std::make_unique<Tree>(3, m_impl->cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
}

PointIndex::~PointIndex() = default;
PointIndex::PointIndex(PointIndex&&) noexcept = default;
PointIndex& PointIndex::operator=(PointIndex&&) noexcept = default;

const std::vector<Vec3>& PointIndex::points() const {
  return m_impl->cloud.points;
}

std::vector<int> PointIndex::nearest(const Vec3& q, int k) const {
  const size_t n = std::min<size_t>(std::max(k, 0), m_impl->cloud.points.size());
  if (n == 0) return {};
  std::vector<size_t> idx(n);
  std::vector<double> d2(n);
  const double query[3] = {q.x(), q.y(), q.z()};
  const size_t found = m_impl->tree->knnSearch(query, n, idx.data(), d2.data());
  // Equal distances in index order, so results do not depend on the tree's layout.
  std::vector<std::pair<double, int>> order;
  for (size_t i = 0; i < found; ++i) order.emplace_back(d2[i], static_cast<int>(idx[i]));
  std::sort(order.begin(), order.end());
  std::vector<int> out;
  for (const auto& [d, i] : order) out.push_back(i);
  return out;
}

int PointIndex::nearest(const Vec3& q) const {
  const std::vector<int> one = nearest(q, 2);
  return one.empty() ? -1 : one.front();
}

std::vector<int> PointIndex::within(const Vec3& q, double radius) const {
  std::vector<std::pair<size_t, double>> hits;
  const double query[3] = {q.x(), q.y(), q.z()};
  nanoflann::SearchParams params;
  params.sorted = true;
  m_impl->tree->radiusSearch(query, radius * radius, hits, params);
  std::vector<std::pair<double, int>> order;
  for (const auto& [i, d] : hits) order.emplace_back(d, static_cast<int>(i));
  std::sort(order.begin(), order.end());
  std::vector<int> out;
  for (const auto& [d, i] : order) out.push_back(i);
  return out;
}

}  // namespace medspring
