// Offscreen renders (EGL, no display): what they show is checked against geometry: a sphere
// covers the share of the image its projected disc does, a figure's panels each show the
// organ, and a pushed frame differs from the rest frame where the tool acted and not elsewhere.
#include <gtest/gtest.h>

#include <cmath>

#include "medspring/core/error.hpp"
#include "medspring/interact/interaction.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/model/surface_model.hpp"
#include "medspring/render/figures.hpp"
#include "medspring/render/slices.hpp"
#include "model/clustered_ball.hpp"

using namespace medspring;

namespace {

bool is_background(const RgbImage& im, int x, int y) {
  const std::uint8_t* p = im.at(x, y);
  return p[0] == kRenderBackground && p[1] == kRenderBackground && p[2] == kRenderBackground;
}

double coverage(const RgbImage& im, int x0, int x1) {
  long covered = 0;
  for (int y = 0; y < im.height; ++y)
    for (int x = x0; x < x1; ++x) covered += !is_background(im, x, y);
  return static_cast<double>(covered) / (static_cast<double>(x1 - x0) * im.height);
}

}  // namespace

TEST(Render, ASphereCoversTheShareOfItsProjectedDisc) {
  OffscreenRenderer r(320, 240);
  const TriMesh sphere = make_icosphere(4, 30.0);
  Scene scene;
  SceneSurface surface;
  surface.vertices = sphere.vertices;
  surface.faces = sphere.faces;
  scene.surfaces.push_back(surface);
  const Camera cam = fit_camera(Vec3::Constant(-30), Vec3::Constant(30), Vec3(0, 1, 0),
                                Vec3(0, 0, 1), 320.0 / 240.0);
  const RgbImage im = r.render(scene, cam);
  ASSERT_EQ(im.width, 320);
  ASSERT_EQ(im.height, 240);
  const double hh = cam.half_height_mm, hw = hh * 320.0 / 240.0;
  const double disc = M_PI * 30.0 * 30.0 / (4 * hw * hh);
  EXPECT_NEAR(coverage(im, 0, im.width), disc, 0.03 * disc);
  // Centred: the disc's middle is covered, the corners are not.
  EXPECT_FALSE(is_background(im, 160, 120));
  EXPECT_TRUE(is_background(im, 2, 2));
  EXPECT_TRUE(is_background(im, 317, 237));
}

TEST(Render, ProjectPutsTheTopOfTheOrganAtTheTopOfTheImage) {
  const Camera cam =
      fit_camera(Vec3::Constant(-30), Vec3::Constant(30), Vec3(0, 1, 0), Vec3(0, 0, 1), 1.0);
  const Eigen::Vector2d top = project(cam, Vec3(0, 0, 30), 200, 200),
                        left = project(cam, Vec3(30, 0, 0), 200, 200);
  EXPECT_NEAR(top.x(), 100, 1e-3);
  EXPECT_LT(top.y(), 30);
  // From the front (LPS +y view), the patient's left (+x) is on the viewer's right.
  EXPECT_GT(left.x(), 170);
}

TEST(Render, ModelFigureShowsTheOrganInEachPanelAndTheInteriorInTheMiddle) {
  Eigen::VectorXd x;
  const SpringModel m = test::clustered_ball(1, x, 0.0, 2);
  OffscreenRenderer r(200, 240);
  const RgbImage im = model_figure(r, m);
  ASSERT_EQ(im.width, 3 * 200 + 2 * 4);
  for (int p = 0; p < 3; ++p) {
    const double c = coverage(im, p * 204, p * 204 + 200);
    EXPECT_GT(c, 0.2) << "panel " << p;
    EXPECT_LT(c, 0.8) << "panel " << p;
  }
  // The spokes (blue lines) show in the middle panel and not in the plain surface's.
  auto bluish = [&](int x0) {
    int n = 0;
    for (int y = 0; y < 240; ++y)
      for (int xx = x0; xx < x0 + 200; ++xx) {
        const std::uint8_t* q = im.at(xx, y);
        n += q[2] > q[0] + 40;
      }
    return n;
  };
  EXPECT_GT(bluish(204), 200);
  EXPECT_EQ(bluish(0), 0);
}

TEST(Render, APushedFrameDiffersWhereTheToolActedAndNowhereElse) {
  const SpringModel m = build_surface_model(make_icosphere(3, 30.0));
  Scenario s;
  s.duration = 0.3;
  s.simulation.solver.kind = SolverKind::Projective;
  Action a;
  a.type = Action::Type::Force;
  a.region.kind = Region::Kind::Pole;
  a.region.pole = "superior";
  a.region.radius_mm = 12;
  a.force_n = Vec3(0, 0, -1.5);
  a.ramp = 0.1;
  s.actions.push_back(a);
  const ScenarioFrames f = scenario_frames(m, s, {0.0, 0.3});
  ASSERT_EQ(f.positions.size(), 2u);
  OffscreenRenderer r(240, 240);
  const RgbImage im = frames_figure(r, {{&m, f.positions[0]}, {&m, f.positions[1]}});
  ASSERT_EQ(im.width, 2 * 240 + 4);
  // Compare the two panels pixel by pixel.
  int changed_top = 0, changed_bottom = 0;
  for (int y = 0; y < 240; ++y)
    for (int x = 0; x < 240; ++x) {
      const std::uint8_t *p = im.at(x, y), *q = im.at(x + 244, y);
      const int d = std::abs(p[0] - q[0]) + std::abs(p[1] - q[1]) + std::abs(p[2] - q[2]);
      if (d > 60) (y < 120 ? changed_top : changed_bottom)++;
    }
  EXPECT_GT(changed_top, 500);                             // the dented, recoloured top
  EXPECT_LT(changed_bottom, changed_top / 20);             // the far side stays as it was
  EXPECT_THROW(scenario_frames(m, s, {0.5}), InputError);  // beyond the scenario
}

TEST(Render, AbsurdSizesAreRefused) {
  EXPECT_THROW(OffscreenRenderer(4, 100000), InputError);
}

TEST(Render, APlaneCutsASphereInACircleOfTheRightRadius) {
  const TriMesh sphere = make_icosphere(4, 30.0);
  const SceneLines cut = plane_cut(sphere.vertices, sphere.faces, Vec3(0, 0, 10), Vec3(0, 0, 1));
  ASSERT_GT(cut.points.size(), 40u);
  ASSERT_EQ(cut.points.size() % 2, 0u);
  double length = 0;
  for (size_t k = 0; k < cut.points.size(); k += 2) {
    EXPECT_NEAR(cut.points[k].z(), 10.0, 1e-9);
    EXPECT_NEAR(std::hypot(cut.points[k].x(), cut.points[k].y()), std::sqrt(30.0 * 30.0 - 100.0),
                0.3);
    length += (cut.points[k + 1] - cut.points[k]).norm();
  }
  EXPECT_NEAR(length, 2 * M_PI * std::sqrt(800.0),
              0.01 * 2 * M_PI * std::sqrt(800.0));  // a closed outline
}

TEST(Render, AVolumeSliceSitsWhereItsVoxelsAreAndIsWindowed) {
  ImageF ct;
  ct.geometry.size = {4, 5, 6};
  ct.geometry.spacing_mm = Vec3(2, 3, 4);
  ct.geometry.origin_mm = Vec3(10, 20, 30);
  ct.data.assign(ct.geometry.num_voxels(), -1000.0f);
  ct.at(1, 2, 3) = 240.0f;  // level 40 + half the width: white
  const SceneImage axial = volume_slice(ct, 2, 3);
  ASSERT_EQ(axial.width, 4);
  ASSERT_EQ(axial.height, 5);
  EXPECT_EQ(axial.rgb[(2 * 4 + 1) * 3], 255);
  EXPECT_EQ(axial.rgb[0], 0);                                   // air below the window
  EXPECT_LT((axial.corner - Vec3(9, 18.5, 42)).norm(), 1e-12);  // voxel (0,0,3)'s outer corner
  EXPECT_LT((axial.u - Vec3(8, 0, 0)).norm(), 1e-12);
  EXPECT_LT((axial.v - Vec3(0, 15, 0)).norm(), 1e-12);
  EXPECT_EQ(volume_slice(ct, 2, 99).width, 4);  // clamped into the volume
}
