#pragma once
/// @file balloon.hpp
/// @brief The balloon: a closed surface that inflates inside an organ and settles on its
/// boundary (Cohen 1991; the paper's section 2.1), kept even by isotropic remeshing and kept
/// free of self-intersections.

#include <functional>
#include <vector>

#include "medspring/image/volume.hpp"
#include "medspring/mesh/tri_mesh.hpp"

namespace medspring {

/// @brief What pushes the balloon: sampled at continuous voxel indices of the image grid.
class BalloonDriver {
 public:
  virtual ~BalloonDriver() = default;
  /// @brief Pressure in [-1, 1] at a point: +1 inflates (looks like the organ), -1 deflates.
  virtual double pressure(const Vec3& ijk) const = 0;
  /// @brief Gradient of the edge potential (LPS, per mm), pointing toward stronger edges.
  virtual Vec3 edge_gradient(const Vec3& ijk) const = 0;
  /// @brief Called every few iterations with the current surface, to re-learn the organ model.
  virtual void update(const TriMesh& surface, int iteration) {}
};

/// @brief Settings of inflate_balloon(). Each force is a fraction of the step per iteration.
struct BalloonOptions {
  double edge_mm = 3.0;            ///< target edge length (mm)
  double step_mm = 1.0;            ///< largest distance a vertex moves in one iteration
  double pressure_weight = 1.0;    ///< inflation / deflation along the normal
  double edge_weight = 0.6;        ///< attraction to the edge map's ridges
  double tension_weight = 0.35;    ///< membrane smoothing: umbrella Laplacian along the normal
  double rigidity_weight = 0.08;   ///< thin-plate smoothing: bi-Laplacian along the normal
  int max_iterations = 800;        ///< hard stop (with stop_on_convergence false: the stop)
  int min_iterations = 30;         ///< do not test convergence before this
  int remesh_every = 4;            ///< iterations between remeshing passes
  int window = 15;                 ///< iterations over which convergence is judged
  double converged_change = 2e-3;  ///< converged when volume and area change less than this
                                   ///< fraction over the window
  /// Stop once the surface has settled (converged_change over the window). False: run all
  /// max_iterations, as the paper stops its balloon after a set number of iterations; the
  /// status then says whether it had settled by the last.
  bool stop_on_convergence = true;
  int first_iteration = 0;     ///< number of the first iteration (a second phase goes on counting)
  bool stop_at_border = true;  ///< touching the image's edge means a leak: stop and report it
  std::vector<int> snapshots;  ///< iterations whose surface is kept (the paper's 0, 50, 100, 150)
  bool progress = true;        ///< show progress on the terminal
};

/// @brief The surface at one iteration.
struct BalloonSnapshot {
  int iteration = 0;
  TriMesh mesh;
};

/// @brief How a balloon run ended.
enum class BalloonStatus {
  Converged,      ///< motion fell below the threshold (by the last iteration, where it runs all)
  MaxIterations,  ///< stopped by the iteration limit, not settled
  ReachedBorder,  ///< touched the edge of the image: leaked out of the organ
  Collapsed,      ///< shrank to nothing: the seed region does not look like the organ
};

/// @brief Result of inflate_balloon().
struct BalloonResult {
  TriMesh mesh;  ///< final surface (LPS mm), closed and outward
  BalloonStatus status = BalloonStatus::MaxIterations;
  int iterations = 0;         ///< iterations run
  int reverted_moves = 0;     ///< vertex moves undone to avoid self-intersection
  int rejected_remeshes = 0;  ///< remeshing passes undone for the same reason
  std::vector<BalloonSnapshot> snapshots;
  std::vector<double> volume_ml;  ///< enclosed volume per iteration
};

/// @brief Evolves `initial` (a small closed surface inside the organ) under the driver's
/// pressure and edge forces and internal smoothing, remeshing as it grows, until it settles.
BalloonResult inflate_balloon(BalloonDriver& driver, const ImageGeometry& grid,
                              const TriMesh& initial, const BalloonOptions& options);

}  // namespace medspring
