// Tissue, the embedding facade: tools by id in mm and N, positions out in mm, every bad
// argument named, and a failed step that leaves the tissue refusing until reset().
#include "medspring/api/tissue.hpp"

#include <gtest/gtest.h>

#include "expect_input_error.hpp"
#include "medspring/core/error.hpp"
#include "medspring/image/phantom.hpp"
#include "medspring/interact/interaction.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/model/surface_model.hpp"

using namespace medspring;
using medspring::test::expect_input_error;

namespace {

Tissue ball() {
  return Tissue(build_surface_model(make_icosphere(2, 30.0)));
}

// The pole along +x of a 30 mm ball, in mm.
const Vec3 kPole(30, 0, 0);

}  // namespace

TEST(Tissue, PositionsComeInMillimetresAndTrianglesAsTheSurfaces) {
  const Tissue t = ball();
  EXPECT_EQ(t.points(), 162);
  EXPECT_EQ(t.surface_points(), 162);
  EXPECT_EQ(t.triangles().size(), 320u);
  const auto p = t.positions_mm();
  ASSERT_EQ(p.rows(), 162);
  for (int i = 0; i < p.rows(); ++i) EXPECT_NEAR(p.row(i).norm(), 30.0, 1e-9);
  std::vector<float> f(3 * 162);
  t.positions_mm(f.data(), f.size());
  EXPECT_NEAR(f[0], p(0, 0), 1e-5);
  std::vector<double> wrong(10);
  expect_input_error([&] { t.positions_mm(wrong.data(), wrong.size()); }, {"positions", "486"});
}

TEST(Tissue, AGraspCarriesTheSurfaceAndTheTissuePullsBack) {
  Tissue t = ball();
  const int g = t.grasp(kPole + Vec3(1, 0, 0), 4.0);  // nearest the pole, even from outside
  t.move_tool(g, kPole + Vec3(8, 0, 0));
  t.step(300);
  const int pole = nearest_surface_point(t.model(), 1e-3 * kPole);
  EXPECT_NEAR(t.positions_mm()(pole, 0), 38.0, 1e-6);
  EXPECT_LT(t.tool_force_n(g).x(), -1e-3);  // the tissue pulls the forceps back toward it
  EXPECT_NEAR(t.time_s(), 0.3, 1e-12);
  t.remove_tool(g);
  EXPECT_TRUE(t.tools().empty());
  t.step(3000);
  EXPECT_NEAR(t.positions_mm()(pole, 0), 30.0, 0.5);  // let go: it goes back
}

TEST(Tissue, APushAndAProbeDentTheSurfaceAndReportTheirForces) {
  Tissue t = ball();
  const int push = t.push(kPole, 6.0, Vec3(-0.3, 0, 0));
  t.step(400);
  const int pole = nearest_surface_point(t.model(), 1e-3 * kPole);
  const double pushed = t.positions_mm()(pole, 0);
  EXPECT_LT(pushed, 29.0);
  EXPECT_NEAR(t.tool_force_n(push).x(), 0.3, 1e-12);  // the tissue pushes back with all of it
  t.set_force(push, Vec3(-0.6, 0, 0));
  t.step(400);
  EXPECT_LT(t.positions_mm()(pole, 0), pushed - 0.5);  // twice the force, deeper
  t.remove_tool(push);
  t.reset();
  const int probe = t.probe(Vec3(36, 0, 0), 5.0);
  t.move_tool(probe, Vec3(32, 0, 0));  // 3 mm into the surface
  t.step(300);
  for (int i = 0; i < t.surface_points(); ++i)
    EXPECT_GE((t.positions_mm().row(i).transpose() - Vec3(32, 0, 0)).norm(), 5.0 - 1e-6) << i;
  EXPECT_GT(t.tool_force_n(probe).x(), 1e-3);  // the tissue pushes the probe back out (+x)
}

TEST(Tissue, BadArgumentsNameWhatIsWrong) {
  Tissue t = ball();
  expect_input_error([&] { t.move_tool(7, kPole); }, {"tool 7", "it has none"});
  const int g = t.grasp(kPole, 3.0);
  expect_input_error([&] { t.tool_force_n(g + 1); }, {"tool 2", "its tools: 1"});
  expect_input_error([&] { t.set_force(g, Vec3(1, 0, 0)); }, {"tool 1", "not a push"});
  expect_input_error([&] { t.grasp(Vec3(std::nan(""), 0, 0), 3.0); }, {"grasp position", "finite"});
  expect_input_error([&] { t.grasp(kPole, -1.0); }, {"grasp radius"});
  expect_input_error([&] { t.probe(kPole, 0.0); }, {"probe radius", "positive"});
  expect_input_error([&] { t.push(kPole, 3.0, Vec3(0, std::nan(""), 0)); }, {"push force"});
  expect_input_error([&] { t.step(-1); }, {"steps -1"});
  expect_input_error([] { simulation_preset("fastest"); },
                     {"fastest", "realtime, accurate or implicit"});
  expect_input_error([] { Tissue::load("/nonexistent/model.json"); }, {"/nonexistent/model.json"});
}

TEST(Tissue, AStepThatFailsLeavesItRefusingUntilReset) {
  // Symplectic Euler far beyond its stable step, with no substeps allowed: the guard gives up.
  SimulationOptions o;
  o.solver.kind = SolverKind::SymplecticEuler;
  o.dt = 0.05;
  o.max_halvings = 0;
  Tissue t(build_surface_model(make_icosphere(2, 30.0)), o);
  const int p = t.push(kPole, 6.0, Vec3(-5, 0, 0));
  EXPECT_THROW(t.step(50), SimulationError);
  try {
    t.step();
    FAIL() << "a step after a failed one must be refused";
  } catch (const SimulationError& e) {
    EXPECT_NE(std::string(e.what()).find("reset()"), std::string::npos) << e.what();
  }
  (void)p;
  t.reset();
  EXPECT_TRUE(t.tools().empty());
  EXPECT_EQ(t.time_s(), 0.0);
  EXPECT_NO_THROW(t.step(3));  // usable again
}

TEST(Tissue, AModelFromThePhantomsImage) {
  const KidneyPhantom p = make_kidney_phantom();
  ImageModelOptions o;
  o.vertices = 162;
  Tissue t(model_from_image(p.ct, p.center_lps, o));
  EXPECT_GT(t.points(), t.surface_points());  // atoms beyond the surface
  EXPECT_NEAR(t.surface_points(), 162, 20);
  const Vec3 anterior =
      t.positions_mm().row(extreme_surface_point(t.model(), -Vec3::UnitY())).transpose();
  const int g = t.grasp(anterior, 4.0);
  t.move_tool(g, anterior + Vec3(0, -5, 0));
  t.step(200);
  EXPECT_GT(t.tool_force_n(g).y(), 1e-3);  // pulled anterior (-y), the kidney pulls back (+y)
}
