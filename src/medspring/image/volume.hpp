#pragma once
/// @file volume.hpp
/// @brief A 3-D image on a grid with its physical geometry, in the patient's LPS frame.
///
/// World coordinates are millimetres in LPS (+x patient Left, +y Posterior, +z Superior), the
/// frame ITK and DICOM use. 3D Slicer shows RAS (x and y negated); ras_to_lps converts.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "medspring/core/types.hpp"

namespace medspring {

/// @brief Where a voxel grid sits in the world.
struct ImageGeometry {
  std::array<int, 3> size = {0, 0, 0};  ///< voxels along i, j, k
  Vec3 spacing_mm = Vec3::Ones();       ///< voxel size along i, j, k
  Vec3 origin_mm = Vec3::Zero();        ///< LPS position of the centre of voxel (0, 0, 0)
  Mat3 direction = Mat3::Identity();    ///< columns: LPS unit directions of the i, j, k axes

  std::size_t num_voxels() const { return static_cast<std::size_t>(size[0]) * size[1] * size[2]; }
  std::size_t linear(int i, int j, int k) const {
    return i + static_cast<std::size_t>(size[0]) * (j + static_cast<std::size_t>(size[1]) * k);
  }
  /// @brief LPS position (mm) of continuous index (i, j, k).
  Vec3 index_to_lps(const Vec3& ijk) const {
    return origin_mm + direction * spacing_mm.cwiseProduct(ijk);
  }
  /// @brief Continuous index of an LPS position (mm).
  Vec3 lps_to_index(const Vec3& lps) const;
  /// @brief Matrix A with lps = A ijk + origin.
  Mat3 index_to_lps_matrix() const { return direction * spacing_mm.asDiagonal(); }
  /// @brief True when a continuous index lies inside the grid's extent (voxel edges included).
  bool contains_index(const Vec3& ijk) const;
  /// @brief Voxel volume in ml.
  double voxel_volume_ml() const { return spacing_mm.prod() / 1000.0; }
  /// @brief True when both grids have the same size and, within tolerance, spacing, origin and
  /// direction.
  bool same_grid(const ImageGeometry& other, double tol_mm = 1e-3) const;
  /// @brief "122x101x112 voxels of 3x3x3 mm" for messages.
  std::string describe() const;
};

/// @brief A scalar volume: geometry and voxels, i fastest.
template <class T>
struct Volume {
  ImageGeometry geometry;
  std::vector<T> data;

  Volume() = default;
  explicit Volume(const ImageGeometry& g, T fill = T{}) : geometry(g), data(g.num_voxels(), fill) {}
  T& at(int i, int j, int k) { return data[geometry.linear(i, j, k)]; }
  const T& at(int i, int j, int k) const { return data[geometry.linear(i, j, k)]; }
  const std::array<int, 3>& size() const { return geometry.size; }
};

using ImageF = Volume<float>;       ///< intensities (CT in HU)
using Mask = Volume<std::uint8_t>;  ///< binary mask: 0 outside, 1 inside

/// @brief 3D Slicer's RAS to ITK's LPS (and back: the same map).
inline Vec3 ras_to_lps(const Vec3& ras) {
  return Vec3(-ras.x(), -ras.y(), ras.z());
}
inline Vec3 lps_to_ras(const Vec3& lps) {
  return Vec3(-lps.x(), -lps.y(), lps.z());
}

/// @brief Trilinear interpolation at a continuous index; values beyond the grid clamp to the edge.
float sample_trilinear(const ImageF& image, const Vec3& ijk);
/// @brief Trilinear interpolation of a mask as a fraction in [0, 1].
float sample_trilinear(const Mask& mask, const Vec3& ijk);

}  // namespace medspring
