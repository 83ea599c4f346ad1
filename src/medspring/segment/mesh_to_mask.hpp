#pragma once
/// @file mesh_to_mask.hpp
/// @brief The voxels a closed surface encloses.

#include "medspring/image/volume.hpp"
#include "medspring/mesh/tri_mesh.hpp"

namespace medspring {

/// @brief Marks every voxel of `grid` whose centre lies inside the closed mesh (LPS mm).
///
/// Casts one ray per voxel row along the i axis and fills between crossings by the non-zero
/// winding rule, so small defects (a flipped face, a touching fold) do not flood a row.
Mask mesh_to_mask(const TriMesh& mesh, const ImageGeometry& grid);

}  // namespace medspring
