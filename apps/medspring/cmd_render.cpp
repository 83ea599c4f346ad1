#include <cstdio>
#include <filesystem>
#include <map>

#include "cli_common.hpp"
#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"
#include "medspring/core/staged_output.hpp"
#include "medspring/mesh/io/mesh_io.hpp"
#include "medspring/model/model_io.hpp"
#include "medspring/render/figures.hpp"

namespace fs = std::filesystem;

namespace medspring::cli {

Command register_render(CLI::App& app) {
  auto job = std::make_shared<RenderJob>();
  CLI::App* sub = app.add_subcommand(
      "render",
      "Figures as PNG without a display: a model (the paper's figure 6), frames of a "
      "scenario (figure 7) or the balloon's snapshots (figure 2)");
  sub->add_option("--model", job->model,
                  "model.json: surface, skeleton and spokes, hybrid; with --scenario, its frames");
  sub->add_option(
      "--scenario", job->scenario,
      "Preset (global-force, grasp, release, probe) or scenario file to show frames of");
  sub->add_option(
      "--times,--time", job->times,
      "Frame times (s), e.g. 0,1.5,4 (default: rest, the first action at its fullest, the end)");
  sub->add_option("--balloon", job->balloon,
                  "A `medspring segment` output folder: its snapshots side by side");
  sub->add_option("--view", job->view,
                  "Look from this side: anterior, posterior, left, right, superior, inferior")
      ->capture_default_str();
  sub->add_option("--width", job->width, "Panel width (pixels)")->capture_default_str();
  sub->add_option("--height", job->height, "Panel height (pixels)")->capture_default_str();
  sub->add_option("--out", job->out, "PNG file to write")->required();
  return {sub, [job] {
            run_render(*job);
            std::printf("render: wrote %s\n", job->out.c_str());
          }};
}

}  // namespace medspring::cli
