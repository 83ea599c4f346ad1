// Linear (P1) against quadratic (P2) tets, and the compressible against the isochoric
// neo-Hookean, on one organ's surface under validate's global-force problem: a load over the
// superior cap along -z (a traction spread by area, over the cap of 30% of the largest extent's
// radius), a Winkler foundation under the whole surface (stiffness per area E over the organ's
// height), sized so that the P1 isochoric FEM's linear push is --push of the height. The same
// mesh's corners for both orders (P2 adds the edges' midpoints), the loads and the foundation
// consistent on each (the quadratic faces' shape functions for P2). Prints, per load fraction,
// each solve's push, peak, volume change and time, and P1's field against P2's over the corner
// nodes. Run by scripts/fem_orders.sh; not a test (the P2 solves take minutes).

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include "medspring/core/error.hpp"
#include "medspring/fem/fem_model.hpp"
#include "medspring/fem/quadratic_mesh.hpp"
#include "medspring/fem/statics.hpp"
#include "medspring/mesh/io/mesh_io.hpp"

namespace medspring {
namespace {

constexpr double kYoung = 5e3, kPoisson = 0.45;
constexpr double kCapOfExtent = 0.3;  // global-force's preset

// Each triangle split into four at its edges' midpoints, in its plane.
TriMesh subdivided(const TriMesh& in) {
  TriMesh out = in;
  out.faces.clear();
  std::map<std::pair<int, int>, int> mid;
  const auto midpoint = [&](int a, int b) {
    const auto key = std::minmax(a, b);
    const auto it = mid.find(key);
    if (it != mid.end()) return it->second;
    out.vertices.push_back(0.5 * (in.vertices[a] + in.vertices[b]));
    return mid[key] = static_cast<int>(out.vertices.size()) - 1;
  };
  for (const Face& f : in.faces) {
    const int ab = midpoint(f[0], f[1]), bc = midpoint(f[1], f[2]), ca = midpoint(f[2], f[0]);
    out.faces.push_back({f[0], ab, ca});
    out.faces.push_back({ab, f[1], bc});
    out.faces.push_back({ca, bc, f[2]});
    out.faces.push_back({ab, bc, ca});
  }
  return out;
}

// One order's problem: nodal loads per unit traction on the cap and the foundation's springs.
struct OrderProblem {
  int order = 1;
  int nodes = 0;
  Eigen::VectorXd unit_force;  // 3n: the cap's traction of 1 Pa along -z, consistent
  std::vector<int> spring_nodes;
  std::vector<double> spring_k;
  std::vector<Vec3> anchors;
};

OrderProblem order_problem(const QuadraticTetMesh& q, int order, double height, double cap_r) {
  OrderProblem p;
  p.order = order;
  p.nodes = order == 2 ? q.num_nodes() : q.linear.num_nodes();
  p.unit_force = Eigen::VectorXd::Zero(3 * p.nodes);
  std::vector<double> share(p.nodes, 0.0);  // each node's consistent share of the area
  double top = -1e300;
  Vec3 pole = Vec3::Zero();
  for (const Vec3& v : q.linear.nodes)
    if (v.z() > top) top = v.z(), pole = v;
  const Vec3 down(0, 0, -1);
  for (size_t f = 0; f < q.boundary.size(); ++f) {
    const Face6& face = q.boundary[f];
    const Vec3 a = q.nodes[face[0]], b = q.nodes[face[1]], c = q.nodes[face[2]];
    const double area = 0.5 * (b - a).cross(c - a).norm();
    bool on_cap = true;
    for (int k = 0; k < 3; ++k) on_cap = on_cap && (q.nodes[face[k]] - pole).norm() < cap_r;
    const std::array<Vec3, 3> unit = {Vec3(1, 0, 0), Vec3(1, 0, 0), Vec3(1, 0, 0)};
    if (order == 1) {
      const auto w = linear_face_loads(area, unit);
      for (int k = 0; k < 3; ++k) {
        share[face[k]] += w[k].x();
        if (on_cap) p.unit_force.segment<3>(3 * face[k]) += w[k].x() * down;
      }
    } else {
      const auto w = quadratic_face_loads(area, unit);
      for (int k = 0; k < 6; ++k) {
        share[face[k]] += w[k].x();
        if (on_cap) p.unit_force.segment<3>(3 * face[k]) += w[k].x() * down;
      }
    }
  }
  const double per_area = kYoung / height;
  const std::vector<Vec3>& nodes = order == 2 ? q.nodes : q.linear.nodes;
  for (int i = 0; i < p.nodes; ++i)
    if (share[i] != 0) {
      p.spring_nodes.push_back(i);
      p.spring_k.push_back(per_area * share[i]);  // a corner's P2 share is 0: no spring there
      p.anchors.push_back(nodes[i]);
    }
  return p;
}

struct Solved {
  Eigen::VectorXd u;  // 3n
  double push_mm = 0, peak_mm = 0, volume_change = 0, seconds = 0;
  bool converged = false;
};

Solved solve(const QuadraticTetMesh& q, const OrderProblem& p, Material m, double traction_pa) {
  const auto t0 = std::chrono::steady_clock::now();
  const Lame lame = lame_from_young(kYoung, kPoisson);
  const FemModel fem =
      p.order == 2 ? FemModel(q, m, lame, "P2") : FemModel(q.linear, m, lame, "P1");
  const AnchoredEnergy energy(fem, p.spring_nodes, p.spring_k, p.anchors);
  StaticLoads loads;
  loads.force = traction_pa * p.unit_force;
  const Eigen::VectorXd rest = fem.rest_positions();
  const StaticResult r =
      solve_static(energy, loads, rest, StaticOptions{}, p.order == 2 ? "P2" : "P1");
  Solved s;
  s.converged = r.converged;
  s.u = r.x - rest;
  double weight = 0;
  for (int i = 0; i < p.nodes; ++i) {
    s.push_mm -= 1e3 * p.unit_force(3 * i + 2) * s.u(3 * i + 2);
    weight -= p.unit_force(3 * i + 2);
  }
  s.push_mm = -s.push_mm / weight;  // the load's mean displacement along -z, as validate's push
  for (int i = 0; i < p.nodes; ++i)
    s.peak_mm = std::max(s.peak_mm, 1e3 * s.u.segment<3>(3 * i).norm());
  s.volume_change = fem.volume(r.x) / fem.volume(rest) - 1;
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

void print(const char* name, const Solved& s) {
  std::printf("  %-26s push %7.3f mm  peak %7.3f mm  volume %+7.3f%%  %6.1f s%s\n", name, s.push_mm,
              s.peak_mm, 100 * s.volume_change, s.seconds, s.converged ? "" : "  (not converged)");
}

// P1's field against P2's over the corner nodes, relative to P2's peak.
void print_difference(const Solved& p1, const Solved& p2, int corners) {
  double sum = 0, worst = 0;
  for (int i = 0; i < corners; ++i) {
    const double d = 1e3 * (p1.u.segment<3>(3 * i) - p2.u.segment<3>(3 * i)).norm();
    sum += d * d;
    worst = std::max(worst, d);
  }
  std::printf(
      "  P1 - P2 over the %d corner nodes: RMS %.2f%%, largest %.2f%% of P2's peak; push "
      "%+.2f%%, peak %+.2f%%\n",
      corners, 100 * std::sqrt(sum / corners) / p2.peak_mm, 100 * worst / p2.peak_mm,
      100 * (p1.push_mm / p2.push_mm - 1), 100 * (p1.peak_mm / p2.peak_mm - 1));
}

int run(int argc, char** argv) {
  if (argc < 2) throw InputError("fem_orders", "usage: fem_orders SURFACE [REFINE=1] [PUSH=0.25]");
  TriMesh surface = read_mesh(argv[1]);
  const int refine = argc > 2 ? std::stoi(argv[2]) : 1;
  const double push = argc > 3 ? std::stod(argv[3]) : 0.25;
  for (Vec3& v : surface.vertices) v *= 1e-3;  // mm to m
  for (int k = 0; k < refine; ++k) surface = subdivided(surface);
  double edge = 0;
  for (const Face& f : surface.faces)
    edge += (surface.vertices[f[0]] - surface.vertices[f[1]]).norm();
  edge /= surface.faces.size();
  TetgenOptions to;
  to.split_boundary = false;
  to.max_volume =
      edge * edge * edge / (6 * std::sqrt(2.0));  // validate's: a regular tet of the edge
  const TetMesh linear = tetrahedralize(surface.vertices, surface.faces, to, argv[1]);
  const QuadraticTetMesh q = quadratic_tet_mesh(linear, argv[1]);
  Vec3 lo = linear.nodes[0], hi = lo;
  for (const Vec3& v : linear.nodes) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  const double height = hi.z() - lo.z(), cap_r = kCapOfExtent * (hi - lo).maxCoeff() * 1.0;
  const OrderProblem p1 = order_problem(q, 1, height, cap_r),
                     p2 = order_problem(q, 2, height, cap_r);
  std::printf(
      "%s: %d corner nodes, %d with the midpoints, %d tets; height %.1f mm; foundation "
      "%.0f N/m in all\n",
      argv[1], linear.num_nodes(), q.num_nodes(), linear.num_tets(), 1e3 * height, [&] {
        double k = 0;
        for (double x : p1.spring_k) k += x;
        return k;
      }());
  // The full load: P1's push under a small traction scaled to the wanted push.
  const double small = 1.0;  // Pa: far inside the linear range of a 5 kPa tissue
  const Solved probe = solve(q, p1, Material::NeoHookeanIsochoric, small);
  const double full = small * push * 1e3 * height / probe.push_mm;
  double cap_area = 0;
  for (int i = 0; i < p1.nodes; ++i) cap_area -= p1.unit_force(3 * i + 2);
  for (double f : {0.25, 1.0}) {
    std::printf("at %.0f%% of the load (%.3g N on a %.0f mm^2 cap):\n", 100 * f,
                f * full * cap_area, 1e6 * cap_area);
    const Solved a = solve(q, p1, Material::NeoHookeanIsochoric, f * full);
    const Solved b = solve(q, p2, Material::NeoHookeanIsochoric, f * full);
    const Solved c = solve(q, p1, Material::NeoHookean, f * full);
    const Solved d = solve(q, p2, Material::NeoHookean, f * full);
    print("P1 isochoric", a);
    print("P2 isochoric", b);
    print("P1 compressible", c);
    print("P2 compressible", d);
    print_difference(a, b, linear.num_nodes());
  }
  return 0;
}

}  // namespace
}  // namespace medspring

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // each line as it comes: the solves are long
  try {
    return medspring::run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fem_orders: %s\n", e.what());
    return 1;
  }
}
