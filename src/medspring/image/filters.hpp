#pragma once
/// @file filters.hpp
/// @brief Smoothing and derivatives on a volume's grid, in physical units.

#include "medspring/image/volume.hpp"

namespace medspring {

/// @brief Separable Gaussian blur with standard deviation `sigma_mm` (per axis in voxels from
/// the spacing), kernel cut at 3 sigma, borders replicated. Sigma below a tenth of a voxel
/// along an axis leaves that axis as it is.
ImageF gaussian_smooth(const ImageF& image, double sigma_mm);

/// @brief Gaussian blur restricted to a box of voxels [lo, hi] (inclusive), for speed: the
/// result has the input's grid, with voxels outside the box copied unblurred.
ImageF gaussian_smooth_box(const ImageF& image, double sigma_mm, const Vec3i& lo, const Vec3i& hi);

/// @brief Gradient magnitude |grad I| in intensity units per mm (central differences in index
/// space mapped through spacing and direction).
ImageF gradient_magnitude(const ImageF& image);

/// @brief Gradient (per mm, LPS frame) of the trilinear interpolant at a continuous index.
Vec3 sample_gradient(const ImageF& image, const Vec3& ijk);

}  // namespace medspring
