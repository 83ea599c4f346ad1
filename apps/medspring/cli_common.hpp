#pragma once
/// @file cli_common.hpp
/// @brief Pieces every subcommand shares: seeds, vectors, JSON output.

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <string>

#include "medspring/core/types.hpp"
#include "medspring/image/volume.hpp"
#include "medspring/mesh/tri_mesh.hpp"

namespace medspring::cli {

/// @brief Parses "x,y,z" (commas or spaces) for the flag named `flag`.
/// @throws InputError naming the flag when it is not three finite numbers
Vec3 parse_vec3(const std::string& text, const std::string& flag);

/// @brief Parses "0,50,100" into non-negative integers.
std::vector<int> parse_int_list(const std::string& text, const std::string& flag);

/// @brief A seed given in one of three frames.
struct SeedArgs {
  std::string ras, lps, voxel;
  /// @brief Adds --seed-ras, --seed-lps and --seed-voxel to a subcommand.
  void add_to(CLI::App* app);
  bool given() const { return !ras.empty() || !lps.empty() || !voxel.empty(); }
  /// @brief The seed in LPS mm on this grid; `name` receives the flag as typed, for messages.
  /// @throws InputError when none or several are given, or the text is malformed
  Vec3 resolve(const ImageGeometry& grid, std::string& name) const;
};

/// @brief Reads a mesh that must be a closed, oriented 2-manifold (an organ's surface).
/// @throws InputError naming the file and what is wrong with it
TriMesh read_closed_surface(const std::string& path);

/// @brief {"x":..,"y":..,"z":..} is verbose; points are [x, y, z] arrays.
nlohmann::json to_json(const Vec3& v);

/// @brief Seconds since `start` (a steady_clock time point).
double seconds_since(std::chrono::steady_clock::time_point start);

/// @brief A subcommand and what running it does (called after the whole line is parsed).
struct Command {
  CLI::App* app = nullptr;
  std::function<void()> run;
};

/// @brief Registers each subcommand.
Command register_segment(CLI::App& app);
Command register_phantom(CLI::App& app);
Command register_info(CLI::App& app);
Command register_demo(CLI::App& app);
Command register_bench(CLI::App& app);
Command register_soak(CLI::App& app);
Command register_medial(CLI::App& app);
Command register_build(CLI::App& app);
Command register_simulate(CLI::App& app);
Command register_pipeline(CLI::App& app);
Command register_tune(CLI::App& app);
Command register_validate(CLI::App& app);
Command register_render(CLI::App& app);
Command register_view(CLI::App& app);

/// @brief Whether progress should be shown (false with --quiet).
bool show_progress();
void set_show_progress(bool on);

}  // namespace medspring::cli
