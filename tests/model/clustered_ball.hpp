#pragma once
// A test model with a spring cluster: an icosphere whose centre point is tied to every vertex by
// clustered springs (one cluster), with the surface's own springs: the hybrid's atom and spokes in
// miniature.

#include <random>

#include "medspring/mesh/icosphere.hpp"
#include "medspring/model/surface_model.hpp"

namespace medspring::test {

/// @param x the rest positions with Gaussian jitter of `jitter` metres (seeded)
inline SpringModel clustered_ball(std::uint32_t seed, Eigen::VectorXd& x, double jitter = 2e-3,
                                  int level = 1) {
  SpringModel m = build_surface_model(make_icosphere(level, 30.0));
  const int c = m.num_points();
  m.rest_positions.conservativeResize(3 * (c + 1));
  m.rest_positions.segment<3>(3 * c) = Vec3(1e-3, -2e-3, 0.5e-3);
  m.mass.conservativeResize(c + 1);
  m.mass[c] = 0.01;
  m.point_damping.conservativeResize(c + 1);
  m.point_damping[c] = 0.0;
  m.clusters = 1;
  for (int i = 0; i < m.surface_points; ++i) {
    Spring s = make_spring({{c, 1.0}, {i, -1.0}}, Vec3::Zero(), SpringFamily::Tie,
                           {400.0 + 10 * i, 0.1}, m.rest_positions);
    s.cluster = 0;
    m.springs.push_back(s);
  }
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, jitter);
  x = m.rest_positions;
  for (int i = 0; i < x.size(); ++i) x[i] += n(rng);
  return m;
}

}  // namespace medspring::test
