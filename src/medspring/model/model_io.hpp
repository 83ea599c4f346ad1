#pragma once
/// @file model_io.hpp
/// @brief model.json: a SpringModel on disk (schema "medspring-model", version 1).
///
/// SI units (m, kg, s, N) like the model itself; rest positions in the image's LPS space.
/// {
///   "format": "medspring-model", "version": 1, "units": "SI", "space": "LPS",
///   "damper_mode": "along-spring" | "isotropic" | "along-spring-everywhere",  (DamperMode)
///   "points": {"count": n, "surface_points": ns,
///              "rest_positions": [[x, y, z], ...], "mass": [...], "point_damping": [...]},
///   "surface_faces": [[a, b, c], ...],            (over the first ns points, outward)
///   "families": {
///     "structural" | "angular" | "return" | "skeleton" | "tie": {   ("spoke": read as "tie")
///       "stiffness": k, "damping": c,             (nominal, N/m and N s/m)
///       "springs": {"points": [[i, j, ...], ...],   (1 to 3 point ids per spring)
///                   "weights": [[1, -1], ...],      (stencil weights, as many as points)
///                   "rest": [...],                  (rest length, m)
///                   "offset": [[bx, by, bz], ...],  (optional: constant term, m; zero if absent)
///                   "cluster": [f, ...],              (optional: cluster id per spring, -1 for
///                   none) "scale": [...]}}},              (optional: each spring's share of k and
///                   c)
///   "clusters": nf,                                 (optional: spring clusters, see
///   spring_model.hpp;
///                                                  "frames" and a spring's "frame" are read as
///                                                  these)
///   "volume": {"modulus": K},                     (optional: bulk modulus, Pa, of the volume the
///                                                  surface faces enclose; V0 is theirs at rest)
///   "provenance": {...},                          (free-form: inputs and settings)
///   "report": {...}                               (free-form: what the builder counted)
/// }
/// A spring's stiffness is scale x the family's, likewise its damping.

#include <nlohmann/json.hpp>
#include <string>

#include "medspring/model/spring_model.hpp"

namespace medspring {

/// @brief The document for `model`, with free-form `provenance` and `report` objects.
nlohmann::json model_to_json(const SpringModel& model,
                             const nlohmann::json& provenance = nlohmann::json::object(),
                             const nlohmann::json& report = nlohmann::json::object());

/// @brief Reads a model document; `name` (the file) appears in error messages. The result
/// passes validate_model().
/// @throws InputError naming the field that is missing, malformed or out of range
SpringModel model_from_json(const nlohmann::json& doc, const std::string& name);

/// @brief Reads model.json from a file.
/// @throws InputError naming the file
SpringModel read_model(const std::string& path, nlohmann::json* provenance = nullptr);

/// @brief Writes model.json atomically (temporary file, then rename).
void write_model(const std::string& path, const SpringModel& model,
                 const nlohmann::json& provenance = nlohmann::json::object(),
                 const nlohmann::json& report = nlohmann::json::object());

/// @brief {"structural": count, "angular": ..., ...}: the model's springs by family.
nlohmann::json springs_by_family(const SpringModel& model);

/// @brief Parses a family name ("structural", ...). @throws InputError(where, ...) otherwise
SpringFamily parse_family(const std::string& text, const std::string& where);

}  // namespace medspring
