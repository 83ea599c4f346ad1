#include <cmath>
#include <cstdio>
#include <filesystem>

#include "medspring/core/error.hpp"
#include "medspring/core/json_read.hpp"
#include "medspring/core/log.hpp"
#include "medspring/core/version.hpp"
#include "medspring/hybrid/hybrid_model.hpp"
#include "medspring/medial/medial_io.hpp"
#include "medspring/model/model_io.hpp"
#include "medspring/pipeline/jobs.hpp"

namespace medspring {

namespace {

// What made the surface: segment.json beside it, when there is one.
nlohmann::json surface_provenance(const std::string& surface) {
  const auto beside = std::filesystem::path(surface).parent_path() / "segment.json";
  std::error_code ec;
  if (!std::filesystem::is_regular_file(beside, ec)) return nlohmann::json();
  try {
    nlohmann::json j = json::read_file(beside.string());
    j.erase("outputs");
    return j;
  } catch (const InputError&) {
    return nlohmann::json();  // provenance is a courtesy; an unreadable one is left out
  }
}

}  // namespace

BuildResult run_build(const BuildJob& job) {
  const TriMesh surface = read_closed_surface(job.surface, job.repair);
  nlohmann::json provenance = {{"surface", job.surface},
                               {"built_by", "medspring " MEDSPRING_VERSION}};
  if (const nlohmann::json seg = surface_provenance(job.surface); !seg.is_null())
    provenance["segment"] = seg;
  SpringModel model;
  nlohmann::json report;
  if (job.surface_only) {
    model = build_surface_model(surface, job.hybrid.surface);
    if (!(job.surface_volume_modulus >= 0) || !std::isfinite(job.surface_volume_modulus))
      throw InputError("bulk modulus (--bulk-modulus)",
                       "is " + std::to_string(job.surface_volume_modulus) +
                           "; expected a finite value >= 0 Pa (0: no volume term)");
    set_volume_modulus(model, job.surface_volume_modulus);
    report = {{"surface_points", model.surface_points},
              {"atoms", 0},
              {"points", model.num_points()},
              {"springs", springs_by_family(model)},
              {"tied_fraction", 0.0}};
    if (model.volume_modulus > 0) {
      report["volume_modulus_pa"] = model.volume_modulus;
      report["rest_volume_ml"] = model.rest_volume * 1e6;
    }
  } else {
    MedialRep rep;
    if (job.medial.empty()) {
      // A surface alone: its medial representation with medial's defaults.
      MedialResult m = medial_from_surface(surface, MedialOptions{}, job.surface);
      rep = std::move(m.rep);
      provenance["medial"] = "computed from the surface (medial's defaults)";
      provenance["medial_metrics"] = m.metrics;
    } else {
      const nlohmann::json doc = json::read_file(job.medial);
      rep = medial_from_json(doc, job.medial);
      provenance["medial"] = job.medial;
      if (doc.contains("settings")) provenance["medial_settings"] = doc["settings"];
    }
    HybridReport r;
    model = build_hybrid_model(surface, rep, job.hybrid, &r);
    report = r.to_json();
  }
  report["kind"] = job.surface_only ? "surface-only" : "hybrid";
  write_model(job.out, model, provenance, report);
  logger().info("wrote {} ({} points, {} springs)", job.out, model.num_points(),
                model.springs.size());
  return {std::move(model), std::move(report), std::move(provenance)};
}

}  // namespace medspring
