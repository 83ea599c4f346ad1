// medspring: the command-line tool. Thin wiring over the library: each subcommand reads files,
// calls one stage, writes files.

#include <CLI/CLI.hpp>
#include <cstdio>

#include "cli_common.hpp"
#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"
#include "medspring/core/version.hpp"
#include "medspring/interact/simulation.hpp"

int main(int argc, char** argv) {
  CLI::App app{"medspring " MEDSPRING_VERSION
               ": real-time soft-tissue models from CT (balloon segmentation, hybrid mass-spring + "
               "medial model)"};
  app.set_version_flag("--version", MEDSPRING_VERSION);
  app.require_subcommand(1);
  std::string log_level = "info";
  bool quiet = false;
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error or off")
      ->capture_default_str();
  app.add_flag("-q,--quiet", quiet, "No progress lines; only warnings and errors in the log");
  namespace cli = medspring::cli;
  const std::vector<cli::Command> commands = {
      cli::register_segment(app),    cli::register_phantom(app),  cli::register_info(app),
      cli::register_demo(app),       cli::register_medial(app),   cli::register_build(app),
      cli::register_simulate(app),   cli::register_pipeline(app), cli::register_tune(app),
      cli::register_render(app),     cli::register_view(app),     cli::register_bench(app),
      cli::register_loop_bench(app), cli::register_soak(app),     cli::register_validate(app)};
  try {
    app.parse(argc, argv);
    medspring::set_log_level(quiet && log_level == "info" ? "warn" : log_level);
    cli::set_show_progress(!quiet);
    for (const auto& c : commands)
      if (c.app->parsed()) c.run();
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const medspring::InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const medspring::SimulationError& e) {
    // The guard could not save a step: the settings, not the program, are at fault.
    std::fprintf(stderr, "error: %s\n", e.what());
    return 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "medspring internal error: %s\n", e.what());
    return 1;
  }
  return 0;
}
