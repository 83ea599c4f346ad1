// When the balloon stops: on convergence by default, or after a set number of iterations (the
// paper's stop, BalloonOptions::stop_on_convergence false), on a driver that inflates it
// inside a sphere.
#include <gtest/gtest.h>

#include <algorithm>

#include "medspring/mesh/icosphere.hpp"
#include "medspring/mesh/topology.hpp"
#include "medspring/segment/balloon.hpp"

using namespace medspring;

namespace {

// Inflates inside a sphere of radius 12 mm about the grid's centre, deflates outside it,
// fading to nothing within 2 mm of its surface (so the balloon comes to rest there).
class SphereDriver : public BalloonDriver {
 public:
  explicit SphereDriver(const ImageGeometry& g) : m_grid(g) {}
  double pressure(const Vec3& ijk) const override {
    return std::clamp((kRadius - (m_grid.index_to_lps(ijk) - kCentre).norm()) / 2, -1.0, 1.0);
  }
  Vec3 edge_gradient(const Vec3&) const override { return Vec3::Zero(); }
  static constexpr double kRadius = 12.0;
  inline static const Vec3 kCentre = Vec3(20, 20, 20);

 private:
  ImageGeometry m_grid;
};

ImageGeometry grid() {
  ImageGeometry g;
  g.size = {41, 41, 41};  // 1 mm voxels, the sphere well inside
  return g;
}

BalloonResult inflate(bool stop_on_convergence, int max_iterations) {
  const ImageGeometry g = grid();
  SphereDriver driver(g);
  BalloonOptions o;
  o.edge_mm = 2.0;
  o.step_mm = 0.5;
  o.max_iterations = max_iterations;
  o.stop_on_convergence = stop_on_convergence;
  o.progress = false;
  return inflate_balloon(driver, g, make_icosphere(2, 3.0, SphereDriver::kCentre), o);
}

double mean_radius(const TriMesh& m) {
  double r = 0;
  for (const Vec3& v : m.vertices) r += (v - SphereDriver::kCentre).norm();
  return r / m.num_vertices();
}

}  // namespace

TEST(BalloonStop, ByDefaultItStopsOnceTheSurfaceHasSettled) {
  const BalloonResult r = inflate(true, 400);
  EXPECT_EQ(r.status, BalloonStatus::Converged);
  EXPECT_LT(r.iterations, 400);
  EXPECT_EQ(static_cast<int>(r.volume_ml.size()), r.iterations);
  EXPECT_NEAR(mean_radius(r.mesh), SphereDriver::kRadius, 1.0);
}

TEST(BalloonStop, WithoutTheConvergenceStopItRunsEveryIteration) {
  const int settled_at = inflate(true, 400).iterations;
  // Past the point it would have stopped: it runs all of them, settled by the last.
  const BalloonResult longer = inflate(false, settled_at + 40);
  EXPECT_EQ(longer.iterations, settled_at + 40);
  EXPECT_EQ(static_cast<int>(longer.volume_ml.size()), settled_at + 40);
  EXPECT_EQ(longer.status, BalloonStatus::Converged);
  EXPECT_NEAR(mean_radius(longer.mesh), SphereDriver::kRadius, 1.0);
  const TopologyReport t = check_topology(longer.mesh);
  EXPECT_TRUE(t.closed && t.manifold) << t.problems();
  // Stopped early, while it still grows: the set number, not settled.
  const BalloonResult shorter = inflate(false, 10);
  EXPECT_EQ(shorter.iterations, 10);
  EXPECT_EQ(shorter.status, BalloonStatus::MaxIterations);
  EXPECT_LT(mean_radius(shorter.mesh), SphereDriver::kRadius - 3);
}
