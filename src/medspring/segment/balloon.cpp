#include "medspring/segment/balloon.hpp"

#include <algorithm>
#include <cmath>
#include <deque>

#include "medspring/core/log.hpp"
#include "medspring/core/progress.hpp"
#include "medspring/mesh/remesh.hpp"
#include "medspring/mesh/self_intersection.hpp"
#include "medspring/mesh/topology.hpp"

namespace medspring {

namespace {

// Passes of undoing the moves of vertices on intersecting faces: each pass reverts the faces
// the last one left touching, and a pass rarely leaves any; past this the whole move is undone.
constexpr int kRevertPasses = 8;
// The working edge never falls below this fraction of the smallest voxel: shorter edges
// resolve nothing the image holds and multiply the vertices.
constexpr double kMinEdgeOfVoxel = 0.25;
// A vertex moves at most this fraction of the working edge an iteration, so one step cannot
// fold a triangle over its neighbour.
constexpr double kMaxStepOfEdge = 0.4;
// The balloon has collapsed when its volume falls below this fraction of a voxel's.
constexpr double kCollapsedVoxels = 1e-3;
// Remeshing while it grows: one round a pass (split, collapse, flip, relax), as the surface
// moves on between passes.
constexpr int kGrowingRemeshRounds = 1;
// The finish: this many passes of this many rounds each at the final size, each kept only if
// it leaves the surface free of self-intersections.
constexpr int kFinishPasses = 3;
constexpr int kFinishRounds = 2;

// Undoes the moves of vertices on intersecting faces until the surface is free of them.
// `before` is intersection-free, so at worst everything returns to it.
int resolve_intersections(TriMesh& mesh, const std::vector<Vec3>& before) {
  int reverted = 0;
  for (int pass = 0; pass < kRevertPasses; ++pass) {
    const auto hits = find_self_intersections(mesh);
    if (hits.empty()) return reverted;
    for (const auto& [f, g] : hits)
      for (int face : {f, g})
        for (int v : mesh.faces[face])
          if (mesh.vertices[v] != before[v]) {
            mesh.vertices[v] = before[v];
            ++reverted;
          }
  }
  if (!find_self_intersections(mesh, 1).empty()) {
    mesh.vertices = before;
  }
  return reverted;
}

bool near_border(const ImageGeometry& grid, const Vec3& ijk) {
  for (int a = 0; a < 3; ++a)
    if (ijk[a] < 0.5 || ijk[a] > grid.size[a] - 1.5) return true;
  return false;
}

double working_edge(const BalloonOptions& o, const ImageGeometry& grid) {
  return std::max(o.edge_mm, kMinEdgeOfVoxel * grid.spacing_mm.minCoeff());
}

// Umbrella Laplacians of the vertices (lap) and of the Laplacian itself (lap2, thin plate).
void laplacians(const TriMesh& mesh, const MeshTopology& topo, std::vector<Vec3>& lap,
                std::vector<Vec3>& lap2) {
  const int nv = mesh.num_vertices();
  lap.assign(nv, Vec3::Zero());
  lap2.assign(nv, Vec3::Zero());
  for (int v = 0; v < nv; ++v) {
    const auto& ring = topo.one_ring[v];
    if (ring.empty()) continue;
    Vec3 c = Vec3::Zero();
    for (int u : ring) c += mesh.vertices[u];
    lap[v] = c / static_cast<double>(ring.size()) - mesh.vertices[v];
  }
  for (int v = 0; v < nv; ++v) {
    const auto& ring = topo.one_ring[v];
    if (ring.empty()) continue;
    Vec3 c = Vec3::Zero();
    for (int u : ring) c += lap[u];
    lap2[v] = c / static_cast<double>(ring.size()) - lap[v];
  }
}

// One iteration's moves along the normals: pressure, edge attraction and smoothing. Returns
// the vertices' mean |move| (mm), or a negative value where a vertex reached the image's
// border (a leak) and stop_at_border asks to stop.
// `lap` and `lap2` are work space.
double balloon_moves(const BalloonDriver& driver, const ImageGeometry& grid, const TriMesh& mesh,
                     const MeshTopology& topo, const BalloonOptions& o, std::vector<Vec3>& moved,
                     std::vector<Vec3>& lap, std::vector<Vec3>& lap2) {
  laplacians(mesh, topo, lap, lap2);
  const int nv = mesh.num_vertices();
  const std::vector<Vec3> normals = vertex_normals(mesh);
  const double min_spacing = grid.spacing_mm.minCoeff();
  const double step = std::min(o.step_mm, kMaxStepOfEdge * working_edge(o, grid));
  moved = mesh.vertices;
  double abs_motion = 0;
  for (int v = 0; v < nv; ++v) {
    const Vec3& n = normals[v];
    const Vec3 ijk = grid.lps_to_index(mesh.vertices[v]);
    if (o.stop_at_border && near_border(grid, ijk)) return -1;
    // Beyond the image there is no organ: a balloon fitting an organ cut off by the image's
    // edge stops there instead of growing on the clamped edge values.
    const double p = grid.contains_index(ijk) ? driver.pressure(ijk) : -1.0;
    // The edge gradient is per mm; scaled by the step it becomes a distance.
    const double e = driver.edge_gradient(ijk).dot(n) * min_spacing;
    double dn = step * (o.pressure_weight * p + o.edge_weight * std::clamp(e, -1.0, 1.0));
    dn += o.tension_weight * lap[v].dot(n) - o.rigidity_weight * lap2[v].dot(n);
    dn = std::clamp(dn, -step, step);
    moved[v] = mesh.vertices[v] + dn * n;
    abs_motion += std::abs(dn);
  }
  return nv ? abs_motion / nv : 0.0;
}

// Whether the surface has settled: neither volume nor area has changed by more than the
// tolerance over the window (vertices may still jitter in place, but the surface no longer
// moves). `history` holds (volume, area) of the last window + 1 iterations.
bool settled(const std::deque<std::pair<double, double>>& history, int iterations,
             const BalloonOptions& o) {
  if (iterations < o.min_iterations || static_cast<int>(history.size()) != o.window + 1)
    return false;
  const auto& [v1, a1] = history.back();
  const auto& [v0, a0] = history.front();
  return std::abs(v1 - v0) / std::max(v1, 1e-12) < o.converged_change &&
         std::abs(a1 - a0) / std::max(a1, 1e-12) < o.converged_change;
}

// Remeshes at the working edge, `passes` times `rounds` rounds, keeping each pass only where
// it leaves the surface free of self-intersections. Returns the passes undone.
int remesh_if_clean(TriMesh& mesh, double edge, int passes, int rounds) {
  int rejected = 0;
  for (int pass = 0; pass < passes; ++pass) {
    TriMesh remeshed = mesh;
    RemeshOptions ro;
    ro.target_edge = edge;
    ro.rounds = rounds;
    remesh_isotropic(remeshed, ro);
    if (find_self_intersections(remeshed, 1).empty())
      mesh = std::move(remeshed);
    else
      ++rejected;
  }
  return rejected;
}

// The balloon as it grows, iteration by iteration.
struct BalloonRun {
  TriMesh mesh;
  MeshTopology topo;
  std::deque<std::pair<double, double>> history;  // (volume, area) over the window
  std::vector<int> snapshots;                     // ascending
  size_t next_snapshot = 0;
  std::vector<Vec3> moved, lap, lap2;  // work space

  // Keeps the surface of iteration `number` where a snapshot asks for it.
  void snapshot(int number, BalloonResult& result) {
    while (next_snapshot < snapshots.size() && snapshots[next_snapshot] <= number) {
      if (snapshots[next_snapshot] == number) result.snapshots.push_back({number, mesh});
      ++next_snapshot;
    }
  }
};

// One iteration: move, undo what would self-intersect, record, test. Returns false where the
// run ends here (result.status then says why).
bool iterate(BalloonRun& run, BalloonDriver& driver, const ImageGeometry& grid,
             const BalloonOptions& o, int it, Progress& progress, BalloonResult& result) {
  const double motion =
      balloon_moves(driver, grid, run.mesh, run.topo, o, run.moved, run.lap, run.lap2);
  if (motion < 0) {
    result.status = BalloonStatus::ReachedBorder;
    return false;
  }
  const std::vector<Vec3> before = run.mesh.vertices;
  run.mesh.vertices = run.moved;
  result.reverted_moves += resolve_intersections(run.mesh, before);
  const double volume = signed_volume(run.mesh) / 1000.0, area = surface_area(run.mesh);
  result.volume_ml.push_back(volume);
  if (volume < kCollapsedVoxels * std::pow(grid.spacing_mm.minCoeff(), 3) / 1000.0 ||
      run.mesh.num_vertices() < 8) {
    result.status = BalloonStatus::Collapsed;
    return false;
  }
  run.history.emplace_back(volume, area);
  if (static_cast<int>(run.history.size()) > o.window + 1) run.history.pop_front();
  progress.update(it + 1, fmt::format("{} vertices, {:.1f} ml, motion {:.3f} mm",
                                      run.mesh.num_vertices(), volume, motion));
  // Settled: the run ends here, unless it is to run every iteration (the paper's stop), in
  // which case the status says whether it had settled by the last.
  const bool still = settled(run.history, it + 1, o);
  result.status = still ? BalloonStatus::Converged : BalloonStatus::MaxIterations;
  if (still && o.stop_on_convergence) return false;
  if (o.remesh_every > 0 && (it + 1) % o.remesh_every == 0) {
    result.rejected_remeshes +=
        remesh_if_clean(run.mesh, working_edge(o, grid), 1, kGrowingRemeshRounds);
    run.topo = build_topology(run.mesh);
    driver.update(run.mesh, it + 1);
  }
  return true;
}

}  // namespace

BalloonResult inflate_balloon(BalloonDriver& driver, const ImageGeometry& grid,
                              const TriMesh& initial, const BalloonOptions& o) {
  BalloonResult result;
  BalloonRun run;
  run.mesh = initial;
  run.topo = build_topology(run.mesh);
  run.snapshots = o.snapshots;
  std::sort(run.snapshots.begin(), run.snapshots.end());
  Progress progress("balloon", o.max_iterations, o.progress);
  int it = 0;
  while (it < o.max_iterations) {
    run.snapshot(o.first_iteration + it, result);
    const bool go_on = iterate(run, driver, grid, o, it, progress, result);
    // A run that ended on convergence counts its last iteration; one that ended on a leak or a
    // collapse does not.
    if (go_on || result.status == BalloonStatus::Converged) ++it;
    if (!go_on) break;
  }
  result.iterations = it;
  for (; run.next_snapshot < run.snapshots.size(); ++run.next_snapshot)
    if (run.snapshots[run.next_snapshot] == o.first_iteration + it)
      result.snapshots.push_back({o.first_iteration + it, run.mesh});
  // Finish on an even mesh: remesh at the final size, then let it settle without remeshing.
  if (result.status == BalloonStatus::Converged || result.status == BalloonStatus::MaxIterations)
    remesh_if_clean(run.mesh, working_edge(o, grid), kFinishPasses, kFinishRounds);
  progress.finish(fmt::format("{} iterations, {} vertices", it, run.mesh.num_vertices()));
  result.mesh = std::move(run.mesh);
  return result;
}

}  // namespace medspring
