#pragma once
/// @file segment_volume.hpp
/// @brief Balloon segmentation of an organ from a CT/MR volume and a seed point, or fitting a
/// balloon to one label of an existing label map.

#include <string>
#include <vector>

#include "medspring/image/volume.hpp"
#include "medspring/segment/balloon.hpp"
#include "medspring/segment/intensity_model.hpp"

namespace medspring {

/// @brief Settings of segment_from_seed() and segment_from_label().
struct SegmentOptions {
  BalloonOptions balloon;   ///< working resolution, forces, iterations, snapshots
  int output_vertices = 0;  ///< resample the final surface to about this many vertices (0: keep)
  double smoothing_mm =
      0;  ///< Gaussian smoothing of the image; 0: half the largest voxel size, at least 1 mm
  double model_radius_mm = 30;   ///< neighbourhood of the seed the intensity model is learned from
  double tolerance_sigma = 3.0;  ///< growth phase: sigmas from the organ's mode that still inflate
  double refine_band_mm =
      0;  ///< refinement phase: how far the surface may move beyond the
          ///< grown one, toward the valleys' bounds; 0: 1.5 voxels; < 0: no refinement
  bool adapt_model = false;  ///< re-centre the model on the balloon's interior as it grows
  double initial_radius_mm =
      0;  ///< starting sphere; 0: as large as the organ-like region allows, 1 to 4 voxels
  std::string seed_name = "seed";  ///< how the seed was given, for error messages
};

/// @brief The bounds a simulation-ready surface meets, besides being closed, manifold and free
/// of self-intersections: the spring model assumes even edges and mostly six neighbours.
struct SurfaceBounds {
  double max_edge_cv = 0.25;   ///< std / mean of the edge lengths
  double min_valence6 = 0.70;  ///< share of vertices with exactly six neighbours
};

/// @brief How the finished surface measures against SurfaceBounds, and what made it so.
struct SurfaceReadiness {
  SurfaceBounds bounds;
  double balloon_edge_cv = 0;        ///< the balloon's own mesh, before any remesh or resampling
  double balloon_valence6 = 0;       ///< the same
  bool remeshed = false;             ///< a final isotropic remesh was kept
  bool untangled = false;            ///< folds left crossing were smoothed open
  double edge_cv = 0, valence6 = 0;  ///< the surface as returned
  bool closed = false;               ///< closed, manifold and oriented
  int self_intersections = 0;
  std::vector<std::string> missed;  ///< the bounds missed, in words (empty: all met)
};

/// @brief A finished segmentation.
struct SegmentResult {
  TriMesh surface;          ///< closed, outward surface (LPS mm)
  Mask mask;                ///< voxels inside the surface, on the input grid
  IntensityModel model;     ///< growth-phase organ model (intensity segmentation only)
  int grow_iterations = 0;  ///< iterations of the growth phase (the rest refined)
  Vec3 seed_lps;            ///< where the user put the seed
  Vec3 start_lps;           ///< where the balloon started (moved to organ-like tissue if needed)
  double start_radius_mm = 0;
  BalloonResult balloon;       ///< iterations, snapshots, status
  SurfaceReadiness readiness;  ///< the surface against the simulation's bounds
};

/// @brief Measures `surface` against the bounds; where it misses the edge or valence bound
/// (or comes within a margin of the edge bound), remeshes it isotropically on itself at its
/// mean edge length (every vertex projected back onto the surface as it was) and keeps the
/// result when it is closed, free of self-intersections and more even; `missed` lists the
/// bounds it still misses.
SurfaceReadiness make_simulation_ready(TriMesh& surface, const SurfaceBounds& bounds = {});

/// @brief Segments the organ containing `seed_lps` by inflating a balloon; the surface is made
/// simulation-ready (make_simulation_ready(), after any resampling), with a warning for each
/// bound it still misses.
///
/// Two phases. Growth: the balloon inflates where the smoothed image is within tolerance of
/// the organ's intensity mode, slowed by edges; narrow bounds keep it from leaking into
/// neighbours of similar intensity through thin fat planes. Refinement: each part of the
/// surface moves to the midpoint between the organ's intensity just inside and the
/// neighbour's just outside (where a blurred step edge lies), within a short band of the
/// grown surface.
/// @throws InputError (named by options.seed_name) when the seed lies outside the volume, in
/// air, or where nothing organ-like surrounds it, or when the balloon leaks to the image border;
/// InputError("--vertices N") when that many vertices would make edges finer than the image
/// supports (max_vertices_for())
SegmentResult segment_from_seed(const ImageF& image, const Vec3& seed_lps,
                                const SegmentOptions& options);

/// @brief Fits a balloon to the voxels of `labels` equal to `label` (a TotalSegmentator or
/// Slicer label map): the same surface quality as from a CT, with the label as the image.
/// @throws InputError("--label N") when the label is absent
SegmentResult segment_from_label(const ImageF& labels, int label, const SegmentOptions& options);

/// @brief The most vertices a surface of `area_mm2` may be resampled to on `grid`: edges no
/// finer than a quarter of the smallest voxel, the balloon's own finest.
int max_vertices_for(double area_mm2, const ImageGeometry& grid);

/// @brief The finest edge length the balloon works at on `grid` (a quarter of its smallest voxel).
double finest_edge_mm(const ImageGeometry& grid);

/// @brief The default smoothing for a grid (half the largest voxel size, at least 1 mm).
double default_smoothing_mm(const ImageGeometry& grid);

/// @brief The default edge length for a grid: the mean voxel size, so the surface resolves
/// what the image resolves.
double default_edge_mm(const ImageGeometry& grid);

/// @brief The settings `medspring segment` uses on this grid: edge length from the voxels, a
/// step of 0.4 of the smallest voxel, library defaults for the rest.
SegmentOptions default_segment_options(const ImageGeometry& grid);

}  // namespace medspring
