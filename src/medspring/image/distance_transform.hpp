#pragma once
/// @file distance_transform.hpp
/// @brief Exact Euclidean distance maps of masks, in mm, honouring anisotropic spacing.
///
/// Felzenszwalb & Huttenlocher, "Distance Transforms of Sampled Functions" (2012): one exact
/// 1-D lower-envelope pass per axis, linear in the number of voxels.

#include "medspring/image/volume.hpp"

namespace medspring {

/// @brief Distance (mm) from each voxel centre to the nearest voxel centre where mask == value;
/// +infinity everywhere when no voxel has that value.
ImageF distance_to_value(const Mask& mask, std::uint8_t value = 1);

/// @brief Signed distance (mm): inside voxels get minus the distance to the nearest outside
/// voxel, outside voxels the distance to the nearest inside voxel. Zero nowhere: the boundary
/// lies between voxels.
ImageF signed_distance(const Mask& mask);

}  // namespace medspring
