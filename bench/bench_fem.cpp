// The finite-element reference's costs on a Kuhn box of soft tissue (E 5 kPa, nu 0.45,
// neo-Hookean), 6 cm across: element assembly (gradient, exact and projected tangent), the
// sparse factorization of the held body's tangent, and whole static solves (a 20% compression
// by the top face, a sphere probed 1 cm into the top). `medspring validate` spends its time in
// these; its kidney mesh at --refine 1 has about 7.5k nodes and 42k tets, like the 20^3 box.
#include <benchmark/benchmark.h>

#include <Eigen/CholmodSupport>

#include "medspring/fem/fem_model.hpp"

using namespace medspring;

namespace {

constexpr double kSide = 0.06;

struct Box {
  TetMesh mesh;
  FemModel fem;
  std::vector<int> bottom, top;
  explicit Box(int cells, int threads = 1)
      : mesh(box_tet_mesh(Vec3::Zero(), Vec3::Constant(kSide), Vec3i::Constant(cells))),
        fem(mesh, Material::NeoHookean, lame_from_young(5e3, 0.45), "box") {
    fem.set_threads(threads);
    for (int i = 0; i < mesh.num_nodes(); ++i) {
      if (mesh.nodes[i].z() < 1e-9) bottom.push_back(i);
      if (mesh.nodes[i].z() > kSide - 1e-9) top.push_back(i);
    }
  }
  // A smooth, finite deformation (a twist and a squash), where tangents are not trivial.
  Eigen::VectorXd deformed() const {
    Eigen::VectorXd x = fem.rest_positions();
    for (int i = 0; i < mesh.num_nodes(); ++i) {
      const Vec3 p = mesh.nodes[i];
      const double a = 0.3 * p.z() / kSide;
      x.segment<3>(3 * i) = Vec3(std::cos(a) * p.x() - std::sin(a) * p.y(),
                                 std::sin(a) * p.x() + std::cos(a) * p.y(), 0.85 * p.z());
    }
    return x;
  }
};

void count(benchmark::State& state, const Box& b) {
  state.counters["nodes"] = b.mesh.num_nodes();
  state.counters["tets"] = b.mesh.num_tets();
}

// Argument 0: cells per side; the last: threads for the element loops.
Box make_box(const benchmark::State& state, int threads_arg) {
  return Box(static_cast<int>(state.range(0)), static_cast<int>(state.range(threads_arg)));
}

void BM_FemGradient(benchmark::State& state) {
  const Box b = make_box(state, 1);
  const Eigen::VectorXd x = b.deformed();
  Eigen::VectorXd g;
  for (auto _ : state) {
    b.fem.gradient(x, g);
    benchmark::DoNotOptimize(g.data());
  }
  count(state, b);
}

void BM_FemTangent(benchmark::State& state) {
  const Box b = make_box(state, 2);
  const Eigen::VectorXd x = b.deformed();
  const bool project = state.range(1) != 0;
  for (auto _ : state) benchmark::DoNotOptimize(b.fem.hessian(x, project).nonZeros());
  count(state, b);
}

// One factorization of the tangent with the bottom held (CHOLMOD supernodal, analysed once).
void BM_FemFactorize(benchmark::State& state) {
  const Box b(static_cast<int>(state.range(0)));
  const Eigen::SparseMatrix<double> h = b.fem.hessian(b.deformed(), true);
  std::vector<int> free_index(h.rows(), 0);
  for (int i : b.bottom)
    for (int a = 0; a < 3; ++a) free_index[3 * i + a] = -1;
  int n = 0;
  for (int& f : free_index)
    if (f == 0) f = n++;
  std::vector<Eigen::Triplet<double>> t;
  for (int c = 0; c < h.outerSize(); ++c)
    for (Eigen::SparseMatrix<double>::InnerIterator it(h, c); it; ++it)
      if (free_index[c] >= 0 && free_index[it.row()] >= free_index[c])
        t.emplace_back(free_index[it.row()], free_index[c], it.value());
  Eigen::SparseMatrix<double> a(n, n);
  a.setFromTriplets(t.begin(), t.end());
  Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>, Eigen::Lower> llt;
  llt.analyzePattern(a);
  for (auto _ : state) {
    llt.factorize(a);
    if (llt.info() != Eigen::Success) state.SkipWithError("the tangent did not factor");
  }
  count(state, b);
}

// The box standing on its bottom face, held in place.
StaticLoads held_at_the_bottom(const Box& b) {
  StaticLoads loads;
  for (int i : b.bottom) {
    loads.fixed.push_back(i);
    loads.targets.push_back(b.mesh.nodes[i]);
  }
  return loads;
}

// One solve (the loads are applied in StaticOptions' increments); counters: mesh and Newton
// iterations.
void solve(benchmark::State& state, const Box& b, const StaticLoads& loads, const char* name) {
  StaticResult r;
  for (auto _ : state)
    r = solve_static(b.fem, loads, b.fem.rest_positions(), StaticOptions{}, name);
  if (!r.converged) state.SkipWithError("the solve did not converge");
  count(state, b);
  state.counters["newton_iterations"] = r.iterations;
}

void BM_StaticCompression(benchmark::State& state) {
  const Box b = make_box(state, 1);
  StaticLoads loads = held_at_the_bottom(b);
  for (int i : b.top) {
    loads.fixed.push_back(i);
    loads.targets.push_back(b.mesh.nodes[i] - Vec3(0, 0, 0.2 * kSide));
  }
  solve(state, b, loads, "compression");
}

void BM_StaticPoke(benchmark::State& state) {
  const Box b = make_box(state, 1);
  StaticLoads loads = held_at_the_bottom(b);
  const double radius = 0.01;
  loads.spheres.push_back({Vec3(kSide / 2, kSide / 2, kSide + radius),
                           Vec3(kSide / 2, kSide / 2, kSide + radius - 0.01), radius});
  for (const Face& f : b.mesh.boundary)
    if (b.mesh.nodes[f[0]].z() > kSide - 1e-9 && b.mesh.nodes[f[1]].z() > kSide - 1e-9 &&
        b.mesh.nodes[f[2]].z() > kSide - 1e-9)
      loads.contact_faces.push_back(f);
  solve(state, b, loads, "probe");
}

BENCHMARK(BM_FemGradient)->ArgsProduct({{10, 20}, {1, 2}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FemTangent)->ArgsProduct({{10, 20}, {0, 1}, {1, 2}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FemFactorize)->Arg(10)->Arg(20)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StaticCompression)
    ->ArgsProduct({{10, 20}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK(BM_StaticPoke)
    ->ArgsProduct({{10, 20}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
