#pragma once
/// @file itk_bridge.hpp
/// @brief The plain-data seam between medspring and ITK.
///
/// ITK ships its own copy of Eigen, which clashes with the system Eigen the rest of medspring
/// uses, so the translation unit that includes ITK sees only this header: arrays and strings.
/// Internal to the image module.

#include <cstdint>
#include <string>
#include <vector>

namespace medspring::itk_bridge {

/// @brief Grid geometry as plain numbers; direction is row-major, columns are axis directions.
struct RawGeometry {
  int size[3] = {0, 0, 0};
  double spacing[3] = {1, 1, 1};
  double origin[3] = {0, 0, 0};
  double direction[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
};

/// @brief A header as read by ITK.
struct RawInfo {
  RawGeometry geometry;
  int dimensions = 0;
  int components = 1;
  std::uint64_t extra_volumes = 1;  ///< product of sizes beyond the third dimension
  int size_2d[2] = {0, 0};          ///< first two sizes, for messages about 2-D images
  std::string pixel_type;
  std::string format;  ///< "NIfTI", "NRRD", "MetaImage", "DICOM"
};

/// @brief Reads the header of a file, or of the largest DICOM series in a folder.
/// @throws InputError naming `path` when ITK cannot read it
RawInfo read_info(const std::string& path, bool folder);

/// @brief Reads the voxels as float (NIfTI scale and offset applied).
/// @throws InputError naming `path` when ITK fails
void read_voxels(const std::string& path, bool folder, RawGeometry& geometry,
                 std::vector<float>& voxels);

/// @brief Pixel types medspring writes.
enum class PixelType { UInt8, Int16, Float32 };

/// @brief Writes voxels (already in range for the type) with compression; format by extension.
/// @throws InputError naming `path` when ITK cannot write it
void write_voxels(const std::string& path, const RawGeometry& geometry,
                  const std::vector<float>& voxels, PixelType type);

/// @brief Writes int16 voxels as a DICOM series (one CT slice per file, slice_0000.dcm ...) into
/// an existing folder, with one study and series UID and per-slice position and orientation.
/// @throws InputError naming `folder` when ITK cannot write it
void write_dicom_series(const std::string& folder, const RawGeometry& geometry,
                        const std::vector<float>& voxels, const std::string& description);

}  // namespace medspring::itk_bridge
