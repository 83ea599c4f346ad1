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

// Undoes the moves of vertices on intersecting faces until the surface is free of them.
// `before` is intersection-free, so at worst everything returns to it.
int resolve_intersections(TriMesh& mesh, const std::vector<Vec3>& before) {
  int reverted = 0;
  for (int pass = 0; pass < 8; ++pass) {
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

}  // namespace

BalloonResult inflate_balloon(BalloonDriver& driver, const ImageGeometry& grid,
                              const TriMesh& initial, const BalloonOptions& o) {
  BalloonResult result;
  TriMesh mesh = initial;
  const double min_spacing = grid.spacing_mm.minCoeff();
  auto target_edge = [&](const TriMesh&) { return std::max(o.edge_mm, 0.25 * min_spacing); };
  std::vector<int> snapshots = o.snapshots;
  std::sort(snapshots.begin(), snapshots.end());
  size_t next_snapshot = 0;
  std::deque<std::pair<double, double>> history;  // (volume, area) over the window
  Progress progress("balloon", o.max_iterations, o.progress);

  MeshTopology topo = build_topology(mesh);
  std::vector<Vec3> lap, lap2, moved;
  int it = 0;
  for (; it < o.max_iterations; ++it) {
    const int number = o.first_iteration + it;
    while (next_snapshot < snapshots.size() && snapshots[next_snapshot] <= number) {
      if (snapshots[next_snapshot] == number) result.snapshots.push_back({number, mesh});
      ++next_snapshot;
    }
    const int nv = mesh.num_vertices();
    const std::vector<Vec3> normals = vertex_normals(mesh);
    const double L = target_edge(mesh);
    const double step = std::min(o.step_mm, 0.4 * L);
    // Umbrella Laplacian and its second application (thin-plate term).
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
    moved = mesh.vertices;
    double abs_motion = 0;
    bool border = false;
    for (int v = 0; v < nv; ++v) {
      const Vec3& n = normals[v];
      const Vec3 ijk = grid.lps_to_index(mesh.vertices[v]);
      if (o.stop_at_border && near_border(grid, ijk)) border = true;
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
    if (border) {
      result.status = BalloonStatus::ReachedBorder;
      break;
    }
    const std::vector<Vec3> before = mesh.vertices;
    mesh.vertices = moved;
    result.reverted_moves += resolve_intersections(mesh, before);

    const double volume = signed_volume(mesh) / 1000.0;
    result.volume_ml.push_back(volume);
    if (volume < 1e-3 * std::pow(min_spacing, 3) / 1000.0 || mesh.num_vertices() < 8) {
      result.status = BalloonStatus::Collapsed;
      break;
    }
    const double mean_motion = nv ? abs_motion / nv : 0.0;
    const double area = surface_area(mesh);
    history.emplace_back(volume, area);
    if (static_cast<int>(history.size()) > o.window + 1) history.pop_front();
    progress.update(
        it + 1, fmt::format("{} vertices, {:.1f} ml, motion {:.3f} mm", nv, volume, mean_motion));
    // Settled when neither volume nor area has changed by more than the tolerance over the
    // window: vertices may still jitter in place, but the surface no longer moves.
    if (it + 1 >= o.min_iterations && static_cast<int>(history.size()) == o.window + 1) {
      const double dv =
          std::abs(history.back().first - history.front().first) / std::max(volume, 1e-12);
      const double da =
          std::abs(history.back().second - history.front().second) / std::max(area, 1e-12);
      if (dv < o.converged_change && da < o.converged_change) {
        result.status = BalloonStatus::Converged;
        ++it;
        break;
      }
    }

    if (o.remesh_every > 0 && (it + 1) % o.remesh_every == 0) {
      TriMesh remeshed = mesh;
      RemeshOptions ro;
      ro.target_edge = target_edge(mesh);
      ro.rounds = 1;
      remesh_isotropic(remeshed, ro);
      if (find_self_intersections(remeshed, 1).empty()) {
        mesh = std::move(remeshed);
      } else {
        ++result.rejected_remeshes;
      }
      topo = build_topology(mesh);
      driver.update(mesh, it + 1);
    }
  }
  result.iterations = it;
  for (; next_snapshot < snapshots.size(); ++next_snapshot)
    if (snapshots[next_snapshot] == o.first_iteration + it)
      result.snapshots.push_back({o.first_iteration + it, mesh});
  // Finish on an even mesh: remesh at the final size, then let it settle without remeshing.
  if (result.status == BalloonStatus::Converged || result.status == BalloonStatus::MaxIterations) {
    for (int pass = 0; pass < 3; ++pass) {
      TriMesh remeshed = mesh;
      RemeshOptions ro;
      ro.target_edge = target_edge(mesh);
      ro.rounds = 2;
      remesh_isotropic(remeshed, ro);
      if (find_self_intersections(remeshed, 1).empty()) mesh = std::move(remeshed);
    }
  }
  progress.finish(fmt::format("{} iterations, {} vertices", it, mesh.num_vertices()));
  result.mesh = std::move(mesh);
  return result;
}

}  // namespace medspring
