#pragma once
/// @file mesh_to_mask.hpp
/// @brief The voxels a closed surface encloses, on a given grid or on one made for it.

#include "medspring/image/volume.hpp"
#include "medspring/mesh/tri_mesh.hpp"

namespace medspring {

/// @brief Marks every voxel of `grid` whose centre lies inside the closed mesh (LPS mm).
///
/// Casts one ray per voxel row along the i axis and fills between crossings by the non-zero
/// winding rule, so small defects (a flipped face, a touching fold) do not flood a row.
Mask mesh_to_mask(const TriMesh& mesh, const ImageGeometry& grid);

/// @brief The voxel size a surface alone is voxelised at (mm, isotropic): its mean edge length
/// or a 32nd of its bounding box's smallest side, whichever is finer, within 0.5 to 3 mm, and
/// coarser where the box would need more than 16 million voxels.
double surface_voxel_mm(const TriMesh& mesh);

/// @brief An LPS-aligned isotropic grid of `voxel_mm` around the mesh's bounding box, with a
/// margin of three voxels on every side, and the voxels the mesh encloses on it.
Mask voxelise_surface(const TriMesh& mesh, double voxel_mm);

}  // namespace medspring
