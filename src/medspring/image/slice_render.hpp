#pragma once
/// @file slice_render.hpp
/// @brief Orthogonal CT slices with mask outlines, as PNG-ready images: the quick look at a
/// segmentation that a radiologist would ask for.

#include <vector>

#include "medspring/core/png.hpp"
#include "medspring/image/volume.hpp"

namespace medspring {

/// @brief A mask drawn as a coloured outline.
struct SliceOutline {
  const Mask* mask = nullptr;
  std::uint8_t r = 255, g = 0, b = 0;
};

/// @brief Settings of render_orthogonal_slices().
struct SliceRenderOptions {
  double window_center = 40;  ///< display window centre (HU): soft tissue
  double window_width = 400;  ///< display window width (HU)
  double pixel_mm = 0;        ///< pixel size; 0: a third of the smallest voxel size
  double field_mm = 0;        ///< square field of view; 0: the whole volume
};

/// @brief Axial, coronal and sagittal slices through `center_lps`, side by side, in the
/// radiological convention (patient's right on the image's left, anterior and superior up).
RgbImage render_orthogonal_slices(const ImageF& image, const Vec3& center_lps,
                                  const std::vector<SliceOutline>& outlines,
                                  const SliceRenderOptions& options = {});

}  // namespace medspring
