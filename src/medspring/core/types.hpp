#pragma once
/// @file types.hpp
/// @brief Small value types shared by every stage.

#include <Eigen/Dense>
#include <array>
#include <cstdint>

namespace medspring {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Vec3i = Eigen::Vector3i;

/// @brief A triangle as three vertex indices, counter-clockwise seen from outside.
using Face = std::array<int, 3>;

}  // namespace medspring
