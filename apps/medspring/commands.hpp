#pragma once
/// @file commands.hpp
/// @brief The segment job, shared by `segment`, `demo` and (later) `pipeline`.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_common.hpp"
#include "segment/segment_volume.hpp"

namespace medspring::cli {

/// @brief Everything `medspring segment` is asked to do.
struct SegmentJob {
  std::string image;             ///< CT/MR volume (with a seed)
  std::string label_map;         ///< or a label map (with a label id)
  int label = -1;
  SeedArgs seed;
  std::string out;               ///< output folder
  std::string format = "ply";    ///< surface format: ply, obj, stl, vtp
  bool ascii = false;            ///< ascii PLY/STL
  int vertices = 0;              ///< target vertex count (0: use edge_mm)
  double edge_mm = 0;            ///< target edge length (0: the mean voxel size)
  std::string reference;         ///< reference mask or label map to score against
  int reference_label = -1;      ///< label id in the reference (-1: any non-zero voxel)
  std::string snapshots;         ///< iterations to save, "0,50,100,150"
  int max_iterations = 800;
  double smoothing_mm = 0;
  SegmentOptions tuning;         ///< advanced: forces and model settings (defaults are the library's)
};

/// @brief Runs a segment job and writes its outputs; returns the summary written to segment.json.
/// @throws InputError for bad input; nothing is left in the output folder then
nlohmann::json run_segment(const SegmentJob& job);

}  // namespace medspring::cli
