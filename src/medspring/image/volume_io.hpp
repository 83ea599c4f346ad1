#pragma once
/// @file volume_io.hpp
/// @brief Reading volumes (NIfTI, NRRD, MetaImage, a DICOM series folder) and writing NIfTI.
///
/// The only place in medspring that includes ITK. Every reader keeps origin, spacing and
/// direction (ITK's LPS world), applies NIfTI's scale and offset, and checks the file holds all
/// the voxels its header promises: a truncated .nii.gz is an error, not a half-black volume.

#include <cstdint>
#include <filesystem>
#include <string>

#include "medspring/image/volume.hpp"

namespace medspring {

/// @brief What a file's header says, read without loading the voxels.
struct VolumeInfo {
  ImageGeometry geometry;
  int dimensions = 0;      ///< 3 for a volume
  int components = 1;      ///< 1 for a scalar image
  std::string pixel_type;  ///< ITK's component type name, e.g. "int", "unsigned_char"
  std::string format;      ///< "NIfTI", "NRRD", "MetaImage" or "DICOM"
};

/// @brief Settings of read_volume().
struct VolumeReadOptions {
  /// Refuse volumes whose float voxels would need more than this many bytes (0: 3/4 of RAM).
  std::uint64_t max_bytes = 0;
};

/// @brief Reads the header of a volume file or DICOM folder.
/// @throws InputError naming the path if it is missing, unreadable, not an image, not a scalar
/// 3-D volume, or larger than the memory limit
VolumeInfo read_volume_info(const std::filesystem::path& path,
                            const VolumeReadOptions& options = {});

/// @brief Reads a scalar 3-D volume as float (CT in HU).
/// @throws InputError as read_volume_info, and for files that end before all their voxels
ImageF read_volume(const std::filesystem::path& path, const VolumeReadOptions& options = {});

/// @brief Writes a mask as NIfTI (uint8) on its grid; the format follows the extension
/// (.nii, .nii.gz, .nrrd, .mha). Writes exactly to `path`: callers stage temporary names.
/// @throws InputError when it cannot be written
void write_mask(const std::filesystem::path& path, const Mask& mask);

/// @brief Writes a volume as a DICOM series (int16, one file per slice) into `folder`, which
/// is created (it must not hold other files). For trying the DICOM path of other tools.
void write_dicom_series(const std::filesystem::path& folder, const ImageF& image,
                        const std::string& description);

/// @brief Writes an intensity volume, rounded to int16 (CT in HU) unless `as_float`.
void write_volume(const std::filesystem::path& path, const ImageF& image, bool as_float = false);

}  // namespace medspring
