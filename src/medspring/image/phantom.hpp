#pragma once
/// @file phantom.hpp
/// @brief CT phantoms with exact masks, medspring's own data: a kidney (the default) and a
/// heart-sized, rounder, thick-walled organ.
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

/// @brief Settings of make_heart_phantom(): a heart-sized organ, about 12 x 9 x 9 cm, whose
/// thick muscular wall holds a blood-filled cavity with a ridged, rough inner wall (as the
/// trabeculae and papillary muscles of a ventricle make it), its long axis pointing to the
/// left, forward and down as a heart's does, in epicardial fat between the lungs.
struct HeartPhantomOptions {
  std::array<int, 3> size = {100, 100, 76};     ///< voxels along i, j, k
  Vec3 spacing_mm = Vec3(1.5, 1.5, 2.0);        ///< voxel size
  double length_mm = 120;                       ///< base to apex
  double width_mm = 90;                         ///< across, at the widest
  double taper = 0.12;                          ///< how much wider the base is than the apex side
  Vec3 cavity_semi_axes_mm = Vec3(46, 28, 28);  ///< cavity: along the long axis, across
  double cavity_shift_mm = 6;    ///< cavity centre toward the base (the apex's wall is thickest)
  int ridges = 12;               ///< trabecular ridges around the cavity's wall
  double ridge_depth = 0.22;     ///< how far a ridge reaches in, as a share of the cavity's radius
  double papillary_depth = 0.3;  ///< the two papillary muscles' reach, the same way
  double roughness = 0.04;       ///< small bumps on the cavity wall, the same way
  double myocardium_hu = 50;     ///< heart muscle
  double blood_hu = 45;          ///< blood in the cavity: native CT, as dense as the muscle
                                 ///< within its noise (contrast: about 350)
  double fat_hu = -90;           ///< epicardial fat
  double fat_mm = 4;             ///< its thickness
  double lung_hu = -850;         ///< lungs around
  double bone_hu = 650;          ///< spine
  double air_hu = -1000;         ///< outside the body
  double blur_mm = 0.9;          ///< scanner point-spread (Gaussian sigma)
  double noise_hu = 12;          ///< Gaussian noise (standard deviation)
  int supersample = 3;           ///< subsamples per axis per voxel (partial volume)
  std::uint32_t seed = 1;        ///< noise seed
};

/// @brief The heart phantom, its exact masks and a seed.
struct HeartPhantom {
  ImageF ct;        ///< intensities in HU
  Mask truth;       ///< the whole organ: wall and cavity (voxel centres inside)
  Mask cavity;      ///< the blood-filled cavity alone
  ImageF labels;    ///< 1: the wall, 2: the cavity, 0: elsewhere
  Vec3 center_lps;  ///< the cavity's centre (mm, LPS): a seed inside both
};

/// @brief Builds the heart phantom on a grid centred on it (direction diag(-1, -1, 1) in LPS,
/// as clinical NIfTI files store it).
HeartPhantom make_heart_phantom(const HeartPhantomOptions& options = {});

/// @brief 0 outside the heart phantom's organ, 1 in its wall, 2 in its cavity (LPS mm, the
/// organ's centre at the origin).
int heart_phantom_part(const HeartPhantomOptions& options, const Vec3& lps);

}  // namespace medspring
