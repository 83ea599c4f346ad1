#pragma once
/// @file mask_ops.hpp
/// @brief Everyday operations on binary masks: counts, components, boundaries, label maps.

#include <vector>

#include "medspring/image/volume.hpp"

namespace medspring {

/// @brief Number of voxels that are set.
std::size_t count_set(const Mask& mask);

/// @brief Labels 6-connected components of the set voxels: 0 outside, 1..n inside, ordered
/// by decreasing size. Returns n; `sizes[c - 1]` is the size of component c.
int label_components(const Mask& mask, std::vector<int>& labels, std::vector<std::size_t>& sizes);

/// @brief The largest 6-connected component alone.
Mask largest_component(const Mask& mask);

/// @brief True when a set voxel lies on the outermost layer of the grid.
bool touches_border(const Mask& mask);

/// @brief Set voxels with at least one 6-neighbour unset (or on the grid's edge).
Mask boundary_voxels(const Mask& mask);

/// @brief Voxels of a label map equal to `label` (compared after rounding).
Mask select_label(const ImageF& labels, int label);

/// @brief Distinct label ids present (rounded, sorted, 0 excluded).
std::vector<int> label_ids(const ImageF& labels);

/// @brief Voxel index of the set voxel deepest inside the mask (largest distance to the outside).
Vec3i deepest_voxel(const Mask& mask, double* depth_mm = nullptr);

}  // namespace medspring
