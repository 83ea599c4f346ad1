#include <algorithm>
#include <cstdio>
#include <sstream>
#include <thread>

#include "cli_common.hpp"
#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"
#include "medspring/core/staged_output.hpp"
#include "medspring/mesh/io/vtk_polydata.hpp"
#include "medspring/model/model_io.hpp"
#include "medspring/validate/validate.hpp"

namespace medspring::cli {

namespace {

struct ValidateJob {
  std::string model, surface_only, out, material = "neo-hookean", fractions = "0.25,0.5,0.75,1";
  std::vector<std::string> scenarios;
  ValidateOptions options;
  bool json = false;
};

std::vector<double> parse_fractions(const std::string& text) {
  std::vector<double> out;
  std::string item;
  std::stringstream in(text);
  while (std::getline(in, item, ',')) {
    try {
      size_t used = 0;
      out.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw InputError("--fractions " + text,
                       "expected numbers separated by commas, such as 0.25,0.5,1");
    }
  }
  return out;
}

// The surface at rest with the three displacements at the full load and the spring models'
// differences from the FEM's, so ParaView shows where each model's error lies.
std::string surface_comparison(const ValidationResult& r, const ScenarioValidation& s) {
  PolyData d;
  d.points = r.surface_points;
  d.triangles = r.surface_faces;
  d.comment = "medspring validate: scenario " + s.name + ", displacements at the full load (m)";
  const size_t m = r.surface_points.size();
  const auto array = [&](const std::string& name, const auto& value) {
    DataArray a{name, 3, {}};
    for (size_t i = 0; i < m; ++i)
      for (int c = 0; c < 3; ++c) a.values.push_back(value(i)[c]);
    d.point_data.push_back(std::move(a));
  };
  array("fem", [&](size_t i) { return s.fem_displacement[i]; });
  for (int k = 0; k < 2; ++k) {
    const std::string name = kValidatedModels[k + 1];
    array(name, [&](size_t i) { return s.model_displacement[k][i]; });
    array(name + "_error",
          [&](size_t i) { return Vec3(s.model_displacement[k][i] - s.fem_displacement[i]); });
  }
  std::ostringstream out;
  write_polydata(out, d);
  return out.str();
}

void run_validate(ValidateJob& job) {
  ValidateOptions& o = job.options;
  o.material = parse_material(job.material);
  o.fractions = parse_fractions(job.fractions);
  if (!job.scenarios.empty()) o.scenarios = job.scenarios;
  const SpringModel hybrid = read_model(job.model);
  const SpringModel surface =
      job.surface_only.empty() ? surface_only_of(hybrid) : read_model(job.surface_only);
  const ValidationResult r = validate_against_fem(hybrid, surface, o);
  nlohmann::json summary = r.summary;
  summary["model"] = job.model;
  summary["surface_only_model"] =
      job.surface_only.empty() ? "the model's surface and its springs" : job.surface_only;
  StagedOutput out(job.out);
  out.write("validation.csv", validation_csv(r));
  for (const ScenarioValidation& s : r.scenarios) {
    write_png(out.stage("force_displacement_" + s.name + ".png"), force_displacement_plot(s));
    write_tet_vtk(out.stage("fem_" + s.name + ".vtk").string(), r.fem_mesh, &s.fem_displacement);
    out.write("surface_" + s.name + ".vtp", surface_comparison(r, s));
  }
  summary["files"] = {
      {"validation.csv", "one row per scenario, load fraction and model"},
      {"force_displacement_<scenario>.png",
       "load (N: the force, or the tool's reaction) against displacement (mm: the region's push, "
       "the tool's "
       "travel); FEM black, hybrid blue, surface-only orange"},
      {"fem_<scenario>.vtk", "the FEM mesh with its displacement at the full load (ParaView)"},
      {"surface_<scenario>.vtp",
       "the surface at rest with each model's displacement at the full load and the spring models' "
       "errors "
       "against the FEM (m; ParaView: Warp By Vector)"}};
  out.write("validation.json", summary.dump(2) + "\n");
  out.commit();
  if (job.json) std::printf("%s\n", summary.dump(2).c_str());
}

}  // namespace

Command register_validate(CLI::App& app) {
  auto a = std::make_shared<ValidateJob>();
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
  sub->add_option("--material", a->material, "neo-hookean or corotational")->capture_default_str();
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
  sub->add_option("--threads", a->options.threads,
                  "Threads for the FEM's element loops (results do not depend on it)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  sub->add_flag("--json", a->json, "Print validation.json to standard output");
  return {sub, [a] { run_validate(*a); }};
}

}  // namespace medspring::cli
