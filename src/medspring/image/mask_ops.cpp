#include "medspring/image/mask_ops.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>

#include "medspring/image/distance_transform.hpp"

namespace medspring {

std::size_t count_set(const Mask& mask) {
  return static_cast<std::size_t>(
      std::count_if(mask.data.begin(), mask.data.end(), [](std::uint8_t v) { return v != 0; }));
}

int label_components(const Mask& mask, std::vector<int>& labels, std::vector<std::size_t>& sizes) {
  const auto& n = mask.geometry.size;
  labels.assign(mask.data.size(), 0);
  sizes.clear();
  std::vector<std::size_t> stack;
  int current = 0;
  for (std::size_t start = 0; start < mask.data.size(); ++start) {
    if (!mask.data[start] || labels[start]) continue;
    ++current;
    std::size_t size = 0;
    stack.push_back(start);
    labels[start] = current;
    while (!stack.empty()) {
      const std::size_t p = stack.back();
      stack.pop_back();
      ++size;
      const int i = static_cast<int>(p % n[0]);
      const int j = static_cast<int>((p / n[0]) % n[1]);
      const int k = static_cast<int>(p / (static_cast<std::size_t>(n[0]) * n[1]));
      const int nb[6][3] = {{i - 1, j, k}, {i + 1, j, k}, {i, j - 1, k},
                            {i, j + 1, k}, {i, j, k - 1}, {i, j, k + 1}};
      for (const auto& c : nb) {
        if (c[0] < 0 || c[1] < 0 || c[2] < 0 || c[0] >= n[0] || c[1] >= n[1] || c[2] >= n[2])
          continue;
        const std::size_t q = mask.geometry.linear(c[0], c[1], c[2]);
        if (mask.data[q] && !labels[q]) {
          labels[q] = current;
          stack.push_back(q);
        }
      }
    }
    sizes.push_back(size);
  }
  // Renumber by decreasing size.
  std::vector<int> order(sizes.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return sizes[a] > sizes[b]; });
  std::vector<int> rank(sizes.size());
  std::vector<std::size_t> sorted(sizes.size());
  for (size_t r = 0; r < order.size(); ++r) {
    rank[order[r]] = static_cast<int>(r) + 1;
    sorted[r] = sizes[order[r]];
  }
  for (int& l : labels)
    if (l) l = rank[l - 1];
  sizes = sorted;
  return current;
}

Mask largest_component(const Mask& mask) {
  std::vector<int> labels;
  std::vector<std::size_t> sizes;
  Mask out(mask.geometry, 0);
  if (label_components(mask, labels, sizes) == 0) return out;
  for (size_t i = 0; i < labels.size(); ++i) out.data[i] = labels[i] == 1;
  return out;
}

bool touches_border(const Mask& mask) {
  const auto& n = mask.geometry.size;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i)
        if ((i == 0 || j == 0 || k == 0 || i == n[0] - 1 || j == n[1] - 1 || k == n[2] - 1) &&
            mask.at(i, j, k))
          return true;
  return false;
}

Mask boundary_voxels(const Mask& mask) {
  const auto& n = mask.geometry.size;
  Mask out(mask.geometry, 0);
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        if (!mask.at(i, j, k)) continue;
        const bool edge =
            i == 0 || j == 0 || k == 0 || i == n[0] - 1 || j == n[1] - 1 || k == n[2] - 1;
        if (edge || !mask.at(i - 1, j, k) || !mask.at(i + 1, j, k) || !mask.at(i, j - 1, k) ||
            !mask.at(i, j + 1, k) || !mask.at(i, j, k - 1) || !mask.at(i, j, k + 1))
          out.at(i, j, k) = 1;
      }
  return out;
}

Mask select_label(const ImageF& labels, int label) {
  Mask out(labels.geometry, 0);
  for (size_t i = 0; i < labels.data.size(); ++i)
    out.data[i] = std::lround(labels.data[i]) == label;
  return out;
}

std::vector<int> label_ids(const ImageF& labels) {
  std::set<long> ids;
  for (float v : labels.data) {
    const long l = std::lround(v);
    if (l != 0) ids.insert(l);
  }
  return std::vector<int>(ids.begin(), ids.end());
}

Vec3i deepest_voxel(const Mask& mask, double* depth_mm) {
  const ImageF sd = signed_distance(mask);
  const auto it = std::min_element(sd.data.begin(), sd.data.end());
  const std::size_t p = static_cast<std::size_t>(it - sd.data.begin());
  const auto& n = mask.geometry.size;
  if (depth_mm) *depth_mm = -*it;
  return Vec3i(static_cast<int>(p % n[0]), static_cast<int>((p / n[0]) % n[1]),
               static_cast<int>(p / (static_cast<std::size_t>(n[0]) * n[1])));
}

}  // namespace medspring
