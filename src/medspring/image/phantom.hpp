#pragma once
/// @file phantom.hpp
/// @brief A kidney-shaped CT phantom with an exact mask: medspring's own default data.
///
/// A bean (bent ellipsoid with a medial hilum notch filled with sinus fat), tilted as kidneys
/// are, in perirenal fat, beside a psoas-like muscle and a vertebra, inside a body outline with
/// air around it. Intensities are CT's (HU); voxels are supersampled for partial volume, blurred
/// by a scanner point-spread function and given Gaussian noise. Deterministic for a seed.

#include <cstdint>

#include "medspring/image/volume.hpp"

namespace medspring {

/// @brief Settings of make_kidney_phantom(). Defaults give a 1.5 x 1.5 x 2.5 mm scan.
struct KidneyPhantomOptions {
  std::array<int, 3> size = {96, 96, 72};  ///< voxels along i, j, k
  Vec3 spacing_mm = Vec3(1.5, 1.5, 2.5);   ///< voxel size (anisotropic, as scans are)
  Vec3 semi_axes_mm = Vec3(27, 21, 52);    ///< kidney half-widths: lateral, AP, cranio-caudal
  double tilt_deg = 15;                    ///< upper pole tilted toward the midline
  double parenchyma_hu = 30;               ///< renal parenchyma (native CT)
  double fat_hu = -85;                     ///< perirenal and sinus fat
  double muscle_hu = 52;                   ///< psoas-like muscle beside the kidney
  double bone_hu = 650;                    ///< vertebra
  double air_hu = -1000;                   ///< outside the body
  double muscle_gap_mm = 5;                ///< fat between kidney and muscle at the closest point
  double blur_mm = 0.9;                    ///< scanner point-spread (Gaussian sigma)
  double noise_hu = 12;                    ///< Gaussian noise (standard deviation)
  int supersample = 3;                     ///< subsamples per axis per voxel (partial volume)
  std::uint32_t seed = 1;                  ///< noise seed
};

/// @brief The phantom image, its exact mask, and where it is.
struct KidneyPhantom {
  ImageF ct;        ///< intensities in HU
  Mask truth;       ///< voxels whose centre lies inside the kidney
  Vec3 center_lps;  ///< kidney centre (mm, LPS): a seed inside the parenchyma
  Vec3 hilum_lps;   ///< a point in the sinus fat deep in the hilum, as the centroid of a
                    ///< C-shaped kidney is (a seed outside the parenchyma)
  Vec3 air_lps;     ///< a point in the air outside the body
};

/// @brief Builds the phantom. The grid is stored RAS-first like clinical NIfTI files
/// (direction diag(-1, -1, 1) in LPS), centred near the kidney.
KidneyPhantom make_kidney_phantom(const KidneyPhantomOptions& options = {});

/// @brief True when an LPS point (mm) lies inside the phantom's kidney.
bool phantom_kidney_contains(const KidneyPhantomOptions& options, const Vec3& lps);

}  // namespace medspring
