#pragma once
/// @file skeleton.hpp
/// @brief The curve skeleton of an organ mask, from its distance map, as a graph of polylines.
///
/// 1. The mask is resampled to an isotropic grid through its signed distance (smooth, and
///    anisotropic voxels stop biasing the result).
/// 2. Exact Euclidean distance map D (mm): the radius of the largest ball inside at each voxel.
/// 3. Ridge paths on the distance map (TEASAR, Sato et al. 2000): from a root at one extremity,
///    shortest paths inside the organ whose cost grows steeply where D is small, so they run
///    along the distance map's ridges. The voxel farthest from the root (by path length inside
///    the organ) is joined to the root; everything within `invalidate_scale` x D of that path is
///    covered; the farthest uncovered voxel is joined to the tree, and so on until nothing is
///    left. A bump smaller than the balls around the path is covered and gains no branch.
/// 4. Each path ran out to the surface; its end is trimmed back to where the maximal ball
///    touches it (the medial axis ends where |tip - p| = D(p)).
/// 5. Terminal branches shorter than `prune_ratio` times the radius at their junction are
///    pruned; branches are smoothed.

#include <string>
#include <vector>

#include "medspring/image/volume.hpp"

namespace medspring {

/// @brief A skeleton branch: a polyline in LPS mm with the medial radius at each point.
struct SkeletonBranch {
  std::vector<Vec3> points;    ///< from node `from` to node `to`
  std::vector<double> radius;  ///< distance to the boundary (mm) at each point
  int from = -1, to = -1;      ///< node indices
  double length() const;
};

/// @brief End points and junctions joined by branches.
struct SkeletonGraph {
  std::vector<Vec3> nodes;  ///< LPS mm
  std::vector<double> node_radius;
  std::vector<SkeletonBranch> branches;
  /// @brief Number of branches meeting at each node.
  std::vector<int> degrees() const;
  double total_length() const;
};

/// @brief Settings of extract_skeleton().
struct SkeletonOptions {
  double grid_mm = 0;  ///< isotropic working voxel; 0: half the smallest voxel, 1 to 2 mm
  double invalidate_scale =
      3.0;  ///< a path covers voxels within this times D, plus half the largest D, of it
  double prune_ratio =
      1.5;  ///< prune terminal branches shorter than this times their junction's radius
  int smoothing_passes =
      10;  ///< Laplacian smoothing of each branch (ends fixed, never leaving the organ)
};

/// @brief What extract_skeleton() saw on the way.
struct SkeletonReport {
  double grid_mm = 0;
  int skeleton_voxels = 0;
  int pruned_branches = 0;
  double max_radius_mm = 0;
};

/// @brief The curve skeleton of `mask` (one 6-connected component, not empty).
/// @throws InputError("mask", ...) when the mask is empty
SkeletonGraph extract_skeleton(const Mask& mask, const SkeletonOptions& options = {},
                               SkeletonReport* report = nullptr);

}  // namespace medspring
