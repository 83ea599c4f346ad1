#pragma once
/// @file mask_metrics.hpp
/// @brief How well a segmentation matches a reference on the same grid.

#include "medspring/image/volume.hpp"

namespace medspring {

/// @brief Overlap and surface distances between two masks.
struct MaskComparison {
  double dice = 0;                      ///< 2 |A n B| / (|A| + |B|)
  double jaccard = 0;                   ///< |A n B| / |A u B|
  double volume_a_ml = 0;               ///< volume of the first mask
  double volume_b_ml = 0;               ///< volume of the second (reference) mask
  double mean_surface_distance_mm = 0;  ///< symmetric mean over both masks' boundary voxels
  double hausdorff95_mm = 0;            ///< 95th percentile of the same distances
  double hausdorff_mm = 0;              ///< maximum of the same distances
};

/// @brief Compares `a` with reference `b`. Surface distances go from each boundary voxel centre
/// of one mask to the nearest boundary voxel centre of the other, in mm, both ways pooled (the
/// convention of the Medical Segmentation Decathlon's surface metrics).
/// @throws InputError("reference", ...) if the grids differ
MaskComparison compare_masks(const Mask& a, const Mask& b);

}  // namespace medspring
