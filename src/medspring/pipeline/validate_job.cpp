#include <sstream>

#include "medspring/core/error.hpp"
#include "medspring/core/staged_output.hpp"
#include "medspring/mesh/io/vtk_polydata.hpp"
#include "medspring/model/model_io.hpp"
#include "medspring/pipeline/jobs.hpp"
#include "medspring/validate/validate.hpp"

namespace medspring {

namespace {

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

}  // namespace

nlohmann::json run_validate(const ValidateJob& job) {
  ValidateOptions o = job.options;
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
  return summary;
}

}  // namespace medspring
