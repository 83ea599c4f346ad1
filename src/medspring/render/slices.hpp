#pragma once
/// @file slices.hpp
/// @brief A CT's orthogonal slices placed in space, and where a surface crosses a plane: the
/// viewer's slices with the segmentation's outline.

#include "medspring/image/volume.hpp"
#include "medspring/render/scene.hpp"

namespace medspring {

/// @brief Slice `at` across `axis` (0: i, sagittal for an axial scan; 1: j, coronal; 2: k,
/// axial) of `ct`, windowed to `level` +- `width`/2 HU (soft tissue by default), as an image in
/// LPS mm covering the slice's voxels. `at` is clamped into the volume.
SceneImage volume_slice(const ImageF& ct, int axis, int at, double level = 40, double width = 400);

/// @brief The plane through `point` with normal `normal` for a slice (mm).
void slice_plane(const ImageF& ct, int axis, int at, Vec3& point, Vec3& normal);

/// @brief Segments (mm) where the triangles cross the plane: a closed surface's outline in it.
SceneLines plane_cut(const std::vector<Vec3>& vertices, const std::vector<Face>& faces,
                     const Vec3& point, const Vec3& normal);

}  // namespace medspring
