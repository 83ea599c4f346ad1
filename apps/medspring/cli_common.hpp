#pragma once
/// @file cli_common.hpp
/// @brief What every subcommand shares: its registration, the seed flags, --quiet.

#include <CLI/CLI.hpp>
#include <functional>

#include "medspring/pipeline/jobs.hpp"

namespace medspring::cli {

/// @brief Adds --seed-ras, --seed-lps and --seed-voxel to a subcommand.
void add_seed_options(CLI::App* app, SeedText& seed);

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
Command register_loop_bench(CLI::App& app);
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
