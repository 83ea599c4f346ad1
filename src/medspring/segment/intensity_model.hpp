#pragma once
/// @file intensity_model.hpp
/// @brief What the organ looks like: its intensity mode and spread learned from the image
/// around the seed, and the two intensities where it gives way to its neighbours. No
/// thresholds come from the user.

#include <vector>

#include "medspring/image/volume.hpp"

namespace medspring {

/// @brief Organ intensity model and the balloon pressure it implies.
///
/// `lower` and `upper` bound what still counts as organ: `tolerance` sigmas from the mode.
struct IntensityModel {
  double mean = 0;         ///< most common organ intensity (the density mode)
  double sigma = 1;        ///< spread of organ intensities, from the mode's half width
  double tolerance = 2.5;  ///< sigmas from the mean still organ where no valley bounds it
  double lower = -1;       ///< below this it is not organ
  double upper = 1;        ///< above this it is not organ

  /// @brief Balloon pressure in [-1, 1]: +1 at the mean, 0 at lower and upper, -1 well beyond.
  double pressure(double value) const {
    const double d = value - mean;
    const double z = d >= 0 ? d / (upper - mean) : d / (mean - lower);
    const double p = 1.0 - z * z;
    return p < -1.0 ? -1.0 : p;
  }
};

/// @brief The mode of a sample's density and its spread: mean = mode, sigma from the narrower
/// half width at half maximum (so a neighbouring tissue's peak does not inflate it), with the
/// kernel's own width removed. lower and upper are set at `tolerance` sigmas.
/// @param bandwidth kernel width; 0 picks Silverman's rule
IntensityModel density_mode(const std::vector<float>& values, double bandwidth = 0,
                            double tolerance = 2.5);

/// @brief Smoothed intensities of voxels whose centres lie within `radius_mm` of `center_lps`.
std::vector<float> sample_ball(const ImageF& image, const Vec3& center_lps, double radius_mm);

/// @brief Smoothed intensities of the voxels set in `mask`.
std::vector<float> sample_mask(const ImageF& image, const Mask& mask);

}  // namespace medspring
