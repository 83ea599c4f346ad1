#include "medspring/medial/skeleton.hpp"

#include <algorithm>
#include <cmath>
#include <queue>

#include "medspring/core/error.hpp"
#include "medspring/image/distance_transform.hpp"
#include "medspring/image/mask_ops.hpp"

namespace medspring {

double SkeletonBranch::length() const {
  double l = 0;
  for (size_t k = 1; k < points.size(); ++k) l += (points[k] - points[k - 1]).norm();
  return l;
}

std::vector<int> SkeletonGraph::degrees() const {
  std::vector<int> d(nodes.size(), 0);
  for (const auto& b : branches) {
    ++d[b.from];
    ++d[b.to];
  }
  return d;
}

double SkeletonGraph::total_length() const {
  double l = 0;
  for (const auto& b : branches) l += b.length();
  return l;
}

namespace {

// The ridge paths' cost per mm is (Dmax / D) to this power: steep enough that a path keeps to
// the ridge around a bend instead of cutting the corner along the inner wall.
constexpr double kRidgePenaltyPower = 3;
// A path covers at least this share of the largest radius around it, near its thin tips too.
constexpr double kCoverFloorOfMaxRadius = 0.5;
// The working grid: half the smallest voxel, from 1 to 2 mm (finer costs time for no better
// ridges; coarser loses a thin organ's).
constexpr double kGridVoxels = 0.5, kFinestGridMm = 1.0, kCoarsestGridMm = 2.0;
// An end is trimmed on while its ball is under this share of the branch's largest (a thin
// tongue of the organ, such as a hilum's lip, leaves a tiny ball almost on the surface).
constexpr double kTrimBelowRadiusShare = 1.0 / 3.0;
// Smoothing moves a point only where its ball keeps this share of its radius, so a curved
// branch never cuts a corner out of the organ.
constexpr double kSmoothingKeepsRadius = 0.8;

// An isotropic, LPS-aligned grid holding the resampled mask (background margin all round)
// and, for its set voxels, compact ids.
struct Grid {
  ImageGeometry g;
  Mask mask;
  std::vector<int> id;             // voxel -> compact id or -1
  std::vector<std::size_t> voxel;  // compact id -> voxel
  std::vector<double> radius;      // compact id -> distance to the boundary (mm)
  ImageF radius_image;             // the same on the grid, 0 outside
  Vec3i coords(std::size_t p) const {
    const auto& n = g.size;
    return Vec3i(static_cast<int>(p % n[0]), static_cast<int>(p / n[0] % n[1]),
                 static_cast<int>(p / (static_cast<std::size_t>(n[0]) * n[1])));
  }
  Vec3 world(int c) const { return g.index_to_lps(coords(voxel[c]).cast<double>()); }
};

Grid resample(const Mask& mask, double h) {
  const ImageGeometry& src = mask.geometry;
  const ImageF sd = signed_distance(mask);
  Vec3 lo = Vec3::Constant(1e300), hi = -lo;
  for (int k = 0; k < src.size[2]; ++k)
    for (int j = 0; j < src.size[1]; ++j)
      for (int i = 0; i < src.size[0]; ++i)
        if (mask.at(i, j, k)) {
          const Vec3 p = src.index_to_lps(Vec3(i, j, k));
          lo = lo.cwiseMin(p);
          hi = hi.cwiseMax(p);
        }
  const double margin = src.spacing_mm.maxCoeff() + 3 * h;
  lo -= Vec3::Constant(margin);
  hi += Vec3::Constant(margin);
  Grid out;
  out.g.spacing_mm = Vec3::Constant(h);
  out.g.origin_mm = lo;
  out.g.direction = Mat3::Identity();
  for (int a = 0; a < 3; ++a) out.g.size[a] = static_cast<int>(std::ceil((hi[a] - lo[a]) / h)) + 1;
  out.mask = Mask(out.g, 0);
  const auto& n = out.g.size;
  for (int k = 1; k < n[2] - 1; ++k)
    for (int j = 1; j < n[1] - 1; ++j)
      for (int i = 1; i < n[0] - 1; ++i) {
        const Vec3 ijk = src.lps_to_index(out.g.index_to_lps(Vec3(i, j, k)));
        // Beyond the source grid nothing is organ (an organ cut off by the image edge ends there).
        const bool inside_grid = (ijk.array() >= -0.5).all() && ijk[0] <= src.size[0] - 0.5 &&
                                 ijk[1] <= src.size[1] - 0.5 && ijk[2] <= src.size[2] - 0.5;
        out.mask.at(i, j, k) = inside_grid && sample_trilinear(sd, ijk) < 0;
      }
  // Keep one component: resampling may split off slivers.
  out.mask = largest_component(out.mask);
  const ImageF d = distance_to_value(out.mask, 0);
  out.id.assign(out.mask.data.size(), -1);
  out.radius_image = ImageF(out.g, 0.f);
  for (std::size_t p = 0; p < out.mask.data.size(); ++p)
    if (out.mask.data[p]) {
      out.id[p] = static_cast<int>(out.voxel.size());
      out.voxel.push_back(p);
      out.radius.push_back(std::max(0.5 * h, d.data[p] - 0.5 * h));
      out.radius_image.data[p] = static_cast<float>(out.radius.back());
    }
  return out;
}

struct Neighbours {
  int offset[26];
  double length[26];
};

Neighbours neighbour_table(const Grid& grid) {
  Neighbours t;
  int c = 0;
  const auto& n = grid.g.size;
  for (int z = -1; z <= 1; ++z)
    for (int y = -1; y <= 1; ++y)
      for (int x = -1; x <= 1; ++x) {
        if (!x && !y && !z) continue;
        t.offset[c] = x + n[0] * (y + n[1] * z);
        t.length[c] = grid.g.spacing_mm.x() * std::sqrt(static_cast<double>(x * x + y * y + z * z));
        ++c;
      }
  return t;
}

// Dijkstra over the set voxels from `source` with edge cost length * weight(target).
void shortest_paths(const Grid& grid, const Neighbours& nb, int source,
                    const std::vector<double>& weight, std::vector<double>& dist,
                    std::vector<int>* parent) {
  const int count = static_cast<int>(grid.voxel.size());
  dist.assign(count, std::numeric_limits<double>::infinity());
  if (parent) parent->assign(count, -1);
  using Entry = std::pair<double, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue;
  dist[source] = 0;
  queue.emplace(0.0, source);
  while (!queue.empty()) {
    const auto [d, c] = queue.top();
    queue.pop();
    if (d > dist[c]) continue;
    const std::size_t p = grid.voxel[c];
    for (int k = 0; k < 26; ++k) {
      const int o = grid.id[p + nb.offset[k]];
      if (o < 0) continue;
      const double nd = d + nb.length[k] * (weight.empty() ? 1.0 : weight[o]);
      if (nd < dist[o]) {
        dist[o] = nd;
        if (parent) (*parent)[o] = c;
        queue.emplace(nd, o);
      }
    }
  }
}

// The union of ridge paths as a graph over compact voxel ids.
struct PathTree {
  std::vector<std::vector<int>> adjacent;  // per compact id (only skeleton voxels used)
  std::vector<char> on_tree;
};

// Marks the voxels within scale x D(c) plus `floor` of a path voxel c as covered.
struct Cover {
  const Grid& grid;
  double scale, floor;
  std::vector<char> covered;
  void operator()(int c) {
    const double h = grid.g.spacing_mm.x();
    const double r = scale * grid.radius[c] + floor;
    const int reach = static_cast<int>(std::ceil(r / h));
    const Vec3i at = grid.coords(grid.voxel[c]);
    const auto& n = grid.g.size;
    for (int z = std::max(0, at.z() - reach); z <= std::min(n[2] - 1, at.z() + reach); ++z)
      for (int y = std::max(0, at.y() - reach); y <= std::min(n[1] - 1, at.y() + reach); ++y)
        for (int x = std::max(0, at.x() - reach); x <= std::min(n[0] - 1, at.x() + reach); ++x) {
          const double d2 = h * h *
                            ((x - at.x()) * (x - at.x()) + (y - at.y()) * (y - at.y()) +
                             (z - at.z()) * (z - at.z()));
          if (d2 > r * r) continue;
          const int o = grid.id[grid.g.linear(x, y, z)];
          if (o >= 0) covered[o] = 1;
        }
  }
};

// From `tip` back along the penalised shortest-path tree until the skeleton is reached, or is
// next door: routes through a thick junction run in parallel lanes a voxel apart and would
// otherwise meet only far down the tree. The path's own voxels are not "the tree" until it is
// finished.
std::vector<int> path_to_tree(const Grid& grid, const Neighbours& nb, const PathTree& tree,
                              const std::vector<int>& parent, int tip) {
  auto tree_neighbour = [&](int c) {
    const std::size_t p = grid.voxel[c];
    for (int k = 0; k < 26; ++k) {
      const int o = grid.id[p + nb.offset[k]];
      if (o >= 0 && tree.on_tree[o]) return o;
    }
    return -1;
  };
  std::vector<int> path = {tip};
  for (int c = tip;;) {
    const int near = tree_neighbour(c);
    const int next = near >= 0 ? near : parent[c];
    if (next < 0) break;  // the root, when the tree is still only the root
    path.push_back(next);
    if (tree.on_tree[next]) break;
    c = next;
  }
  return path;
}

PathTree teasar(const Grid& grid, double scale) {
  const Neighbours nb = neighbour_table(grid);
  const int count = static_cast<int>(grid.voxel.size());
  // Root: the voxel farthest (inside the organ) from an arbitrary one, so it sits at an extremity.
  std::vector<double> dist;
  shortest_paths(grid, nb, 0, {}, dist, nullptr);
  const int root = static_cast<int>(std::max_element(dist.begin(), dist.end()) - dist.begin());
  std::vector<double> from_root;
  shortest_paths(grid, nb, root, {}, from_root, nullptr);
  // Penalised paths: a cost of (Dmax / D)^3 per mm keeps them on the distance map's ridges,
  // where every side is as far away as it can be, even around bends (where a milder penalty
  // such as TEASAR's own lets them cut the corner along the inner wall).
  const double dmax = *std::max_element(grid.radius.begin(), grid.radius.end());
  std::vector<double> weight(count);
  for (int c = 0; c < count; ++c) weight[c] = std::pow(dmax / grid.radius[c], kRidgePenaltyPower);
  std::vector<double> cost;
  std::vector<int> parent;
  shortest_paths(grid, nb, root, weight, cost, &parent);

  PathTree tree;
  tree.adjacent.assign(count, {});
  tree.on_tree.assign(count, 0);
  tree.on_tree[root] = 1;
  // Near the tips D is small; a floor of half the largest radius keeps a path from growing a
  // twin beside its own thin end.
  const double h = grid.g.spacing_mm.x();
  Cover cover{grid, scale, std::max(2 * h, kCoverFloorOfMaxRadius * dmax),
              std::vector<char>(count, 0)};
  cover(root);
  while (true) {
    int tip = -1;
    double best = -1;
    for (int c = 0; c < count; ++c)
      if (!cover.covered[c] && from_root[c] > best) {
        best = from_root[c];
        tip = c;
      }
    if (tip < 0) break;
    const std::vector<int> path = path_to_tree(grid, nb, tree, parent, tip);
    for (size_t k = 0; k + 1 < path.size(); ++k) {
      tree.adjacent[path[k]].push_back(path[k + 1]);
      tree.adjacent[path[k + 1]].push_back(path[k]);
    }
    for (int v : path) {
      tree.on_tree[v] = 1;
      cover(v);
    }
  }
  return tree;
}

SkeletonGraph to_graph(const Grid& grid, const PathTree& tree) {
  SkeletonGraph g;
  const int count = static_cast<int>(grid.voxel.size());
  std::vector<int> node_of(count, -1);
  for (int c = 0; c < count; ++c)
    if (tree.on_tree[c] && tree.adjacent[c].size() != 2) {
      node_of[c] = static_cast<int>(g.nodes.size());
      g.nodes.push_back(grid.world(c));
      g.node_radius.push_back(grid.radius[c]);
    }
  std::vector<char> walked(count, 0);
  for (int c = 0; c < count; ++c) {
    if (node_of[c] < 0) continue;
    for (int first : tree.adjacent[c]) {
      if (walked[first] && node_of[first] < 0) continue;
      SkeletonBranch b;
      b.from = node_of[c];
      b.points.push_back(grid.world(c));
      b.radius.push_back(grid.radius[c]);
      int prev = c, cur = first;
      while (node_of[cur] < 0) {
        walked[cur] = 1;
        b.points.push_back(grid.world(cur));
        b.radius.push_back(grid.radius[cur]);
        const int next =
            tree.adjacent[cur][0] == prev ? tree.adjacent[cur][1] : tree.adjacent[cur][0];
        prev = cur;
        cur = next;
      }
      b.to = node_of[cur];
      // Node-to-node branches are found from both ends; keep one.
      if (b.points.size() == 1 && b.from > b.to) continue;
      b.points.push_back(grid.world(cur));
      b.radius.push_back(grid.radius[cur]);
      g.branches.push_back(std::move(b));
    }
  }
  return g;
}

void reverse(SkeletonBranch& b) {
  std::reverse(b.points.begin(), b.points.end());
  std::reverse(b.radius.begin(), b.radius.end());
  std::swap(b.from, b.to);
}

// A path ran on to the surface. Between the medial axis's true end and the tip, the tip itself
// is the nearest boundary point (D(p) = |p - tip|); deeper in, D(p) < |p - tip|. So the tail
// goes while D(p) is within a voxel of |p - tip|, and on while the ball stays tiny.
void trim_ends(SkeletonGraph& g, double h) {
  const std::vector<int> deg = g.degrees();
  for (auto& b : g.branches)
    for (int side = 0; side < 2; ++side) {
      if (deg[side == 0 ? b.to : b.from] == 1 && b.points.size() > 2) {
        if (side == 1) reverse(b);  // work on the `to` end
        const Vec3 tip = b.points.back();
        size_t keep = b.points.size();
        while (keep > 2 && (b.points[keep - 1] - tip).norm() < b.radius[keep - 1] + h) --keep;
        // A thin tongue of the organ (the lip of a kidney's hilum) leaves an end with a tiny ball,
        // almost on the surface: trim on to a third of the branch's largest radius.
        const double rmax = *std::max_element(b.radius.begin(), b.radius.begin() + keep);
        while (keep > 2 && b.radius[keep - 1] < kTrimBelowRadiusShare * rmax) --keep;
        b.points.resize(keep);
        b.radius.resize(keep);
        g.nodes[b.to] = b.points.back();
        g.node_radius[b.to] = b.radius.back();
        if (side == 1) reverse(b);
      }
    }
}

void drop_unused_nodes(SkeletonGraph& g) {
  const std::vector<int> deg = g.degrees();
  std::vector<int> map(g.nodes.size(), -1);
  SkeletonGraph out;
  for (size_t i = 0; i < g.nodes.size(); ++i)
    if (deg[i] > 0 || g.branches.empty()) {
      map[i] = static_cast<int>(out.nodes.size());
      out.nodes.push_back(g.nodes[i]);
      out.node_radius.push_back(g.node_radius[i]);
      if (g.branches.empty()) break;  // a lone point: keep one node
    }
  for (auto b : g.branches) {
    b.from = map[b.from];
    b.to = map[b.to];
    out.branches.push_back(std::move(b));
  }
  g = std::move(out);
}

int prune(SkeletonGraph& g, double ratio) {
  int pruned = 0;
  for (bool changed = true; changed;) {
    changed = false;
    std::vector<int> deg = g.degrees();
    int worst = -1;
    double worst_score = 1e300;
    for (size_t b = 0; b < g.branches.size(); ++b) {
      const auto& br = g.branches[b];
      const bool from_end = deg[br.from] == 1, to_end = deg[br.to] == 1;
      if (from_end == to_end) continue;  // not terminal, or a lone branch between two ends
      const int junction = from_end ? br.to : br.from;
      const double score = br.length() / std::max(g.node_radius[junction], 1e-9);
      if (score < ratio && score < worst_score) {
        worst_score = score;
        worst = static_cast<int>(b);
      }
    }
    if (worst >= 0) {
      g.branches.erase(g.branches.begin() + worst);
      ++pruned;
      changed = true;
    }
    // Merge the two branches through a node left with exactly two.
    deg = g.degrees();
    for (size_t node = 0; node < g.nodes.size() && !changed; ++node) {
      if (deg[node] != 2) continue;
      std::vector<int> at;
      for (size_t b = 0; b < g.branches.size(); ++b)
        if (g.branches[b].from == static_cast<int>(node) ||
            g.branches[b].to == static_cast<int>(node))
          at.push_back(static_cast<int>(b));
      if (at.size() != 2) continue;
      SkeletonBranch a = g.branches[at[0]], c = g.branches[at[1]];
      if (a.to != static_cast<int>(node)) reverse(a);
      if (c.from != static_cast<int>(node)) reverse(c);
      if (a.from == c.to) continue;  // a closed loop keeps its node
      a.points.insert(a.points.end(), c.points.begin() + 1, c.points.end());
      a.radius.insert(a.radius.end(), c.radius.begin() + 1, c.radius.end());
      a.to = c.to;
      g.branches.erase(g.branches.begin() + std::max(at[0], at[1]));
      g.branches.erase(g.branches.begin() + std::min(at[0], at[1]));
      g.branches.push_back(std::move(a));
      changed = true;
    }
  }
  drop_unused_nodes(g);
  return pruned;
}

// Laplacian smoothing with the ends fixed. A move is taken only where the point stays well
// inside (its ball shrinks by less than a fifth), so smoothing a curved branch never cuts a
// corner out of the organ (the sinus of a C-shaped kidney lies right there).
void smooth(SkeletonGraph& g, int passes, const ImageF& radius) {
  auto r_at = [&](const Vec3& p) {
    return static_cast<double>(sample_trilinear(radius, radius.geometry.lps_to_index(p)));
  };
  for (auto& b : g.branches) {
    if (b.points.size() < 3) continue;
    for (int p = 0; p < passes; ++p) {
      std::vector<Vec3> next = b.points;
      for (size_t k = 1; k + 1 < b.points.size(); ++k) {
        const Vec3 q = 0.25 * b.points[k - 1] + 0.5 * b.points[k] + 0.25 * b.points[k + 1];
        const double rq = r_at(q);
        if (rq >= kSmoothingKeepsRadius * b.radius[k]) {
          next[k] = q;
          b.radius[k] = std::max(rq, 0.0);
        }
      }
      b.points = std::move(next);
    }
  }
}

}  // namespace

SkeletonGraph extract_skeleton(const Mask& mask, const SkeletonOptions& o, SkeletonReport* report) {
  if (count_set(mask) == 0) throw InputError("mask", "is empty; expected the organ's voxels set");
  const double h = o.grid_mm > 0 ? o.grid_mm
                                 : std::clamp(kGridVoxels * mask.geometry.spacing_mm.minCoeff(),
                                              kFinestGridMm, kCoarsestGridMm);
  const Grid grid = resample(mask, h);
  if (grid.voxel.empty())
    throw InputError("mask", "has no part thick enough to keep at " + std::to_string(h) + " mm");
  const PathTree tree = teasar(grid, o.invalidate_scale);
  SkeletonGraph graph = to_graph(grid, tree);
  if (graph.nodes.empty()) {  // a ball: its skeleton is its centre
    const int c = static_cast<int>(std::max_element(grid.radius.begin(), grid.radius.end()) -
                                   grid.radius.begin());
    graph.nodes.push_back(grid.world(c));
    graph.node_radius.push_back(grid.radius[c]);
  }
  trim_ends(graph, h);
  const int pruned = prune(graph, o.prune_ratio);
  smooth(graph, o.smoothing_passes, grid.radius_image);
  if (report) {
    report->grid_mm = h;
    int on = 0;
    for (char c : tree.on_tree) on += c;
    report->skeleton_voxels = on;
    report->pruned_branches = pruned;
    report->max_radius_mm = *std::max_element(grid.radius.begin(), grid.radius.end());
  }
  return graph;
}

}  // namespace medspring
