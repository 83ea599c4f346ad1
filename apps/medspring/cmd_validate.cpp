#include <algorithm>
#include <cstdio>
#include <thread>

#include "cli_common.hpp"
#include "medspring/pipeline/jobs.hpp"

namespace medspring::cli {

Command register_validate(CLI::App& app) {
  auto a = std::make_shared<ValidateJob>();
  auto json = std::make_shared<bool>(false);
  a->options.threads = std::max(1u, std::thread::hardware_concurrency());
  CLI::App* sub = app.add_subcommand("validate",
                                     "Compare the hybrid and surface-only models with a "
                                     "finite-element reference (TetGen mesh, hyperelastic FEM)");
  sub->add_option("--model", a->model,
                  "The hybrid model.json (from `medspring build` or `pipeline`)")
      ->required();
  sub->add_option(
      "--surface-only", a->surface_only,
      "The surface-only model to compare (default: the hybrid's surface and its springs)");
  sub->add_option("--out", a->out,
                  "Output folder: validation.json, validation.csv, force_displacement_*.png, "
                  "fem_*.vtk, surface_*.vtp")
      ->required();
  sub->add_option(
      "--scenario", a->scenarios,
      "Preset (global-force, grasp, probe) or scenario file; repeat for several (default: "
      "the three presets)");
  sub->add_option("--E", a->options.young_pa, "Young's modulus of the FEM (Pa)")
      ->capture_default_str();
  sub->add_option("--nu", a->options.poisson, "Poisson's ratio of the FEM")->capture_default_str();
  sub->add_option("--material", a->material, "neo-hookean, neo-hookean-isochoric or corotational")
      ->capture_default_str();
  sub->add_option("--refine", a->options.refine,
                  "Subdivisions of the surface for the FEM mesh (each: 4x the triangles)")
      ->capture_default_str();
  sub->add_option(
         "--refine-local", a->options.refine_local,
         "More subdivisions near each probe's path and grasp's region, where the FEM needs "
         "them to converge (0 to 3)")
      ->capture_default_str();
  sub->add_option("--fractions", a->fractions, "Load fractions to solve at, ascending (the curves)")
      ->capture_default_str();
  sub->add_option("--calibrate-at", a->options.calibration_fraction,
                  "Fraction of the global-force load the spring models are calibrated at")
      ->capture_default_str();
  sub->add_flag("!--one-factor", a->options.fit_shape,
                "Calibrate one stiffness factor only (the push), without fitting the spokes' (or "
                "the surface-only model's angular "
                "springs') share to the FEM's displacement field");
  sub->add_option("--push", a->options.push_fraction,
                  "Global-force pushes the FEM's top by about this fraction of the height")
      ->capture_default_str();
  sub->add_option("--min-push", a->options.min_push_fraction,
                  "Global-force's load rises where the FEM's push falls under this fraction of "
                  "the height")
      ->capture_default_str();
  sub->add_option("--support-pole", a->options.support_pole,
                  "Pole of the surface the organ's bed holds (superior, inferior, left, right, "
                  "anterior, posterior)")
      ->capture_default_str();
  sub->add_option("--support-radius", a->options.support_radius,
                  "Radius of the support patch, as a fraction of the organ's largest extent")
      ->capture_default_str();
  sub->add_option("--support-modulus", a->options.support_young_ratio,
                  "Young's modulus of the surroundings under the patch, over the organ's")
      ->capture_default_str();
  sub->add_option("--threads", a->options.threads,
                  "Threads for the FEM's element loops (results do not depend on it)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  sub->add_flag("--json", *json, "Print validation.json to standard output");
  return {sub, [a, json] {
            const nlohmann::json summary = run_validate(*a);
            if (*json) std::printf("%s\n", summary.dump(2).c_str());
          }};
}

}  // namespace medspring::cli
