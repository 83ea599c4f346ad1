#pragma once
// Finite-difference checks shared by the force tests.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "medspring/model/spring_forces.hpp"

namespace medspring::test {

/// Every `stride`-th coordinate's force equals minus the central difference of the energy.
inline void expect_forces_are_minus_the_energy_gradient(const SpringModel& m,
                                                        const Eigen::VectorXd& x, int stride) {
  Eigen::VectorXd f = Eigen::VectorXd::Zero(x.size());
  add_elastic_forces(m, x, f);
  const double h = 1e-7;
  for (int i = 0; i < x.size(); i += stride) {
    Eigen::VectorXd xp = x, xm = x;
    xp[i] += h;
    xm[i] -= h;
    const double fd = -(elastic_energy(m, xp) - elastic_energy(m, xm)) / (2 * h);
    EXPECT_NEAR(f[i], fd, 1e-6 * std::max(1.0, std::abs(fd))) << i;
  }
}

}  // namespace medspring::test
