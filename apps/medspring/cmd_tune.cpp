#include <cstdio>

#include "cli_common.hpp"
#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"
#include "medspring/core/plot.hpp"
#include "medspring/core/staged_output.hpp"
#include "medspring/interact/interaction.hpp"
#include "medspring/model/model_io.hpp"
#include "medspring/scenario/scenario.hpp"
#include "medspring/tune/tune.hpp"

namespace medspring::cli {

Command register_tune(CLI::App& app) {
  auto a = std::make_shared<TuneJob>();
  CLI::App* sub = app.add_subcommand("tune",
                                     "Fit the model's stiffness to a force-displacement target "
                                     "(the paper's scheme and a calibrator)");
  sub->add_option("--model", a->model, "model.json from `medspring build`")->required();
  sub->add_option("--out", a->out, "Output folder: tune.csv, tune.png, tune.json, tuned_model.json")
      ->required();
  sub->add_option("--point", a->point, "Surface point to load (default: the --pole)");
  sub->add_option("--pole", a->pole,
                  "Load the extreme surface point this way: anterior, posterior, superior, ...")
      ->capture_default_str();
  sub->add_option("--force-n", a->force,
                  "Force on the point's neighbourhood (N, LPS x,y,z; default: 1 N into the "
                  "anterior surface)")
      ->capture_default_str();
  sub->add_option("--radius-mm", a->target.radius_mm,
                  "The load spreads over surface points within this radius")
      ->capture_default_str();
  sub->add_option("--min-mm", a->target.min_mm, "Smallest acceptable settled displacement (mm)")
      ->capture_default_str();
  sub->add_option("--max-mm", a->target.max_mm, "Largest acceptable settled displacement (mm)")
      ->capture_default_str();
  sub->add_option("--interior-min-mm", a->target.interior_min_mm,
                  "The paper's interior test: nearest atom's smallest displacement");
  sub->add_option("--interior-max-mm", a->target.interior_max_mm, "... and largest");
  sub->add_option("--iterations", a->iterations,
                  "Most evaluations per start (paper) or in all (calibrator)")
      ->capture_default_str();
  sub->add_option("--method", a->method, "paper, calibrate or both")
      ->check(CLI::IsMember({"paper", "calibrate", "both"}))
      ->capture_default_str();
  sub->add_option("--scaling", a->scaling,
                  "What a scale multiplies: stiffness (the springs' k and c; the organ keeps its "
                  "mass) or paper (c, m and k together, as the paper does)")
      ->capture_default_str();
  sub->add_option("--scales", a->scales,
                  "Apply these scales, surface[,interior], instead of searching (how the pipeline "
                  "gives the surface-only model its hybrid's surface scale)");
  return {sub, [a] { std::printf("%s\n", run_tune(*a).dump(2).c_str()); }};
}

}  // namespace medspring::cli
