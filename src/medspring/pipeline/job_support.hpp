#pragma once
/// @file job_support.hpp
/// @brief What the jobs share: seeds given as text, lists and vectors from text, closed
/// surfaces read with their problems named, points as JSON.

#include <chrono>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "medspring/core/types.hpp"
#include "medspring/image/volume.hpp"
#include "medspring/mesh/tri_mesh.hpp"

namespace medspring {

/// @brief Parses "x,y,z" (commas or spaces) given as `flag`.
/// @throws InputError naming the flag when it is not three finite numbers
Vec3 parse_vec3(const std::string& text, const std::string& flag);

/// @brief Parses "0,50,100" into non-negative integers. @throws InputError naming `flag`
std::vector<int> parse_int_list(const std::string& text, const std::string& flag);

/// @brief A seed as the user typed it, in one of three frames (exactly one is non-empty).
struct SeedText {
  std::string ras;    ///< "x,y,z" in RAS mm (3D Slicer's coordinates)
  std::string lps;    ///< "x,y,z" in LPS mm (ITK's and DICOM's)
  std::string voxel;  ///< "i,j,k", a voxel index from 0 (may be fractional)
  bool given() const { return !ras.empty() || !lps.empty() || !voxel.empty(); }
  /// @brief The seed in LPS mm on `grid`; `name` receives it as the flag it came from.
  /// @throws InputError when none or several are given, or the text is malformed
  Vec3 resolve(const ImageGeometry& grid, std::string& name) const;
};

/// @brief Reads a mesh that must be a closed, oriented 2-manifold (an organ's surface), in the
/// frame its header declares (LPS when it declares none).
/// @param repair weld, drop stray faces, orient and close holes first (repair_surface())
/// @throws InputError naming the file, what is wrong with it and where (`flag` is the option
/// that would repair it), when it is not closed, manifold and oriented, or in several pieces
/// (after repair, if asked); a surface turned inside out is turned outward
TriMesh read_closed_surface(const std::string& path, bool repair = false,
                            const std::string& flag = "--repair");

/// @brief The voxels of one organ: any non-zero voxel of a binary mask (`label` < 0), or those
/// of a label map equal to `label`.
/// @throws InputError naming the file or the label: non-integer values, several labels and no
/// `label`, a label that is absent, no voxel set
Mask read_organ_voxels(const std::string& path, int label);

/// @brief [x, y, z] rounded to thousandths (micrometres, for positions in mm).
nlohmann::json to_json(const Vec3& v);

/// @brief Seconds since `start` (a steady_clock time point).
double seconds_since(std::chrono::steady_clock::time_point start);

}  // namespace medspring
