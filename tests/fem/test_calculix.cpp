// medspring's finite elements against an independent solver: validate's global-force problem
// (an ellipsoid organ of linear tets, the isochoric neo-Hookean tissue, an elastic foundation
// under its surface, a load spread over its superior pole) written as a CalculiX deck (C3D4,
// *HYPERELASTIC, NEO HOOKE, NLGEOM, SPRING1 elements for the foundation) and solved by `ccx`.
// The displacement fields agree within 1% RMS of the peak at the calibration load (a quarter)
// and at the full load. Without `ccx` the test fails: it is a dependency (install-deps.sh).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "medspring/fem/fem_model.hpp"
#include "medspring/fem/statics.hpp"
#include "medspring/fem/tet_mesh.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "test_support.hpp"

namespace medspring {
namespace {

const Vec3 kAxes(0.014, 0.018, 0.040);  // m, long along z (superior), like a kidney
constexpr double kYoung = 5e3, kPoisson = 0.45;
constexpr double kCapOfExtent = 0.3;    // the loaded cap's radius, as global-force's preset
constexpr double kPushOfHeight = 0.25;  // the full load's linear push, of the height
constexpr double kCalibrationShare = 0.25;

// The global-force problem: the mesh, each surface node's area, the foundation's springs and
// the load at its full size.
struct GlobalForceProblem {
  TetMesh mesh;
  std::vector<int> surface;        // nodes on the boundary
  std::vector<double> spring_n_m;  // per surface node: the foundation's stiffness (N/m)
  Eigen::VectorXd force;           // 3n at the full load (N)
  Lame lame;
};

std::vector<double> node_areas(const TetMesh& mesh) {
  std::vector<double> area(mesh.num_nodes(), 0.0);
  for (const Face& f : mesh.boundary) {
    const Vec3 a = mesh.nodes[f[0]], b = mesh.nodes[f[1]], c = mesh.nodes[f[2]];
    const double third = (b - a).cross(c - a).norm() / 6;
    for (int v : f) area[v] += third;
  }
  return area;
}

// A Winkler foundation as stiff per area as a layer of the tissue's modulus as thick as the
// organ is high, and a load over the superior cap by area, along -z.
GlobalForceProblem make_problem() {
  GlobalForceProblem p;
  TriMesh surface = make_icosphere(2, 1.0);
  for (Vec3& v : surface.vertices) v = v.cwiseProduct(kAxes);
  p.mesh = tetrahedralize(surface.vertices, surface.faces, TetgenOptions{}, "ellipsoid");
  p.lame = lame_from_young(kYoung, kPoisson);
  const std::vector<double> area = node_areas(p.mesh);
  const double height = 2 * kAxes.z(), per_area = kYoung / height;
  const Vec3 top(0, 0, kAxes.z());
  p.force = Eigen::VectorXd::Zero(3 * p.mesh.num_nodes());
  for (int i = 0; i < p.mesh.num_nodes(); ++i) {
    if (area[i] == 0) continue;
    p.surface.push_back(i);
    p.spring_n_m.push_back(per_area * area[i]);
    if ((p.mesh.nodes[i] - top).norm() < kCapOfExtent * height) p.force(3 * i + 2) = -area[i];
  }
  return p;
}

StaticResult solve_medspring(const GlobalForceProblem& p, double scale) {
  const FemModel fem(p.mesh, Material::NeoHookeanIsochoric, p.lame, "ellipsoid");
  std::vector<Vec3> anchors;
  for (int i : p.surface) anchors.push_back(p.mesh.nodes[i]);
  const AnchoredEnergy energy(fem, p.surface, p.spring_n_m, anchors);
  StaticLoads loads;
  loads.force = scale * p.force;
  Eigen::VectorXd x0(3 * p.mesh.num_nodes());
  for (int i = 0; i < p.mesh.num_nodes(); ++i) x0.segment<3>(3 * i) = p.mesh.nodes[i];
  return solve_static(energy, loads, x0, StaticOptions{}, "medspring");
}

// The deck: nodes and C3D4s (1-based), the material (C10 = mu / 2, D1 = 2 / K: CalculiX's
// U = C10 (I1bar - 3) + (J - 1)^2 / D1 is medspring's isochoric form), a SPRING1 per surface
// node and axis, and one NLGEOM step with the load.
std::string calculix_deck(const GlobalForceProblem& p, double scale) {
  std::ostringstream d;
  d << std::scientific << std::setprecision(12);  // ccx reads numbers of 20 characters at most
  d << "*NODE, NSET=NALL\n";
  for (int i = 0; i < p.mesh.num_nodes(); ++i)
    d << i + 1 << ", " << p.mesh.nodes[i].x() << ", " << p.mesh.nodes[i].y() << ", "
      << p.mesh.nodes[i].z() << "\n";
  d << "*ELEMENT, TYPE=C3D4, ELSET=EALL\n";
  for (size_t t = 0; t < p.mesh.tets.size(); ++t) {
    const Tet& e = p.mesh.tets[t];
    d << t + 1 << ", " << e[0] + 1 << ", " << e[1] + 1 << ", " << e[2] + 1 << ", " << e[3] + 1
      << "\n";
  }
  d << "*MATERIAL, NAME=TISSUE\n*HYPERELASTIC, NEO HOOKE\n"
    << p.lame.mu / 2 << ", " << 2 / bulk_modulus(p.lame) << "\n"
    << "*SOLID SECTION, ELSET=EALL, MATERIAL=TISSUE\n";
  // SPRING1 takes one stiffness per element set: one set per node and axis.
  size_t id = p.mesh.tets.size();
  for (size_t k = 0; k < p.surface.size(); ++k)
    for (int axis = 1; axis <= 3; ++axis) {
      const std::string set = "S" + std::to_string(k) + "_" + std::to_string(axis);
      d << "*ELEMENT, TYPE=SPRING1, ELSET=" << set << "\n"
        << ++id << ", " << p.surface[k] + 1 << "\n"
        << "*SPRING, ELSET=" << set << "\n"
        << axis << "\n"
        << p.spring_n_m[k] << "\n";
    }
  d << "*STEP, NLGEOM, INC=1000\n*STATIC\n0.1, 1.0, 1e-6, 0.25\n*CLOAD\n";
  for (int i = 0; i < p.mesh.num_nodes(); ++i)
    for (int axis = 0; axis < 3; ++axis)
      if (p.force(3 * i + axis) != 0)
        d << i + 1 << ", " << axis + 1 << ", " << scale * p.force(3 * i + axis) << "\n";
  d << "*NODE PRINT, NSET=NALL\nU\n*END STEP\n";
  return d.str();
}

// The last displacement block of a CalculiX .dat file, per node (3n); empty if none.
Eigen::VectorXd last_displacements(const std::filesystem::path& dat, int n) {
  std::ifstream in(dat);
  std::string line;
  Eigen::VectorXd u;
  while (std::getline(in, line)) {
    if (line.find("displacements (vx,vy,vz)") == std::string::npos) continue;
    u = Eigen::VectorXd::Zero(3 * n);
    int read = 0;
    while (read < n && std::getline(in, line)) {
      std::istringstream row(line);
      int node;
      double x, y, z;
      if (!(row >> node >> x >> y >> z)) continue;
      u.segment<3>(3 * (node - 1)) = Vec3(x, y, z);
      ++read;
    }
    if (read < n) return Eigen::VectorXd();
  }
  return u;
}

struct FieldAgreement {
  double rms_of_peak = 0, max_of_peak = 0, peak_mm = 0, push_ratio = 0;
};

FieldAgreement compare(const GlobalForceProblem& p, const Eigen::VectorXd& ours,
                       const Eigen::VectorXd& theirs) {
  const int n = p.mesh.num_nodes();
  double sum = 0, worst = 0, peak = 0, push_ours = 0, push_theirs = 0;
  for (int i = 0; i < n; ++i) {
    const double miss = (ours.segment<3>(3 * i) - theirs.segment<3>(3 * i)).norm();
    sum += miss * miss;
    worst = std::max(worst, miss);
    peak = std::max(peak, ours.segment<3>(3 * i).norm());
    push_ours += p.force(3 * i + 2) * ours(3 * i + 2);
    push_theirs += p.force(3 * i + 2) * theirs(3 * i + 2);
  }
  return {std::sqrt(sum / n) / peak, worst / peak, 1e3 * peak, push_theirs / push_ours};
}

TEST(CalculiX, AgreesWithMedspringsLinearTetsOnTheGlobalForceProblem) {
  const test::RunResult which = test::run_command("command -v ccx");
  ASSERT_EQ(which.status, 0) << "ccx (CalculiX, Debian's calculix-ccx) is not on PATH: "
                                "scripts/install-deps.sh installs it";
  const GlobalForceProblem p = make_problem();
  const int n = p.mesh.num_nodes();
  // The full load's size: the linear push of a small one scaled to a quarter of the height.
  double area_sum = 0;
  for (int i = 0; i < n; ++i) area_sum -= p.force(3 * i + 2);
  const double probe_n = 1e-4;
  const StaticResult small = solve_medspring(p, probe_n / area_sum);
  ASSERT_TRUE(small.converged);
  double push = 0;
  for (int i = 0; i < n; ++i)
    push += -p.force(3 * i + 2) / area_sum * (p.mesh.nodes[i].z() - small.x(3 * i + 2));
  const double full = probe_n / area_sum * kPushOfHeight * 2 * kAxes.z() / push;
  const test::TempDir dir("calculix");
  for (double share : {kCalibrationShare, 1.0}) {
    const StaticResult ours = solve_medspring(p, share * full);
    ASSERT_TRUE(ours.converged) << share;
    Eigen::VectorXd u(3 * n);
    for (int i = 0; i < n; ++i) u.segment<3>(3 * i) = ours.x.segment<3>(3 * i) - p.mesh.nodes[i];
    std::ofstream(dir / "deck.inp") << calculix_deck(p, share * full);
    const test::RunResult run =
        test::run_command("cd '" + dir.path().string() + "' && OMP_NUM_THREADS=1 ccx -i deck");
    ASSERT_EQ(run.status, 0) << run.output;
    const Eigen::VectorXd theirs = last_displacements(dir / "deck.dat", n);
    ASSERT_EQ(theirs.size(), 3 * n) << "no displacements in CalculiX's output:\n" << run.output;
    const FieldAgreement a = compare(p, u, theirs);
    std::printf(
        "CalculiX at %.0f%% of the load (%.4g N, %d nodes, %zu tets): peak %.2f mm, RMS "
        "difference %.2e of the peak, largest %.2e, push CalculiX/medspring %.6f\n",
        100 * share, share * full * area_sum, n, p.mesh.tets.size(), a.peak_mm, 100 * a.rms_of_peak,
        100 * a.max_of_peak, a.push_ratio);
    EXPECT_LT(a.rms_of_peak, 0.01) << share;
  }
}

}  // namespace
}  // namespace medspring
