#pragma once
// A test model with a stiff interior: an icosphere (162 points) whose centre is tied to every
// surface point by plain springs far stiffer than the surface's, like the hybrid's spokes.

#include "medspring/mesh/icosphere.hpp"
#include "medspring/model/surface_model.hpp"

namespace medspring::test {

/// @param spoke_stiffness N/m, 100x the surface's structural springs by default
inline SpringModel stiff_interior_model(double spoke_stiffness = 100 * 40.0,
                                        double spoke_damping = 100 * 0.02) {
  SpringModel m = build_surface_model(make_icosphere(2, 30.0));
  const int centre = m.num_points();
  m.rest_positions.conservativeResize(3 * (centre + 1));
  m.rest_positions.segment<3>(3 * centre).setZero();
  m.mass.conservativeResize(centre + 1);
  m.mass[centre] = 0.01;
  m.point_damping.conservativeResize(centre + 1);
  m.point_damping[centre] = 0.02;
  for (int i = 0; i < m.surface_points; ++i) {
    Spring s;
    s.points = {centre, i, -1};
    s.weights = {1, -1, 0};
    s.count = 2;
    s.rest = m.rest_positions.segment<3>(3 * i).norm();
    s.stiffness = spoke_stiffness;
    s.damping = spoke_damping;
    s.family = SpringFamily::Tie;
    m.springs.push_back(s);
  }
  return m;
}

}  // namespace medspring::test
