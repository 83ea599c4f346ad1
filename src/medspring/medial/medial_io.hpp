#pragma once
/// @file medial_io.hpp
/// @brief medial.json (schema "medspring-medial", version 1) and ParaView views of the
/// skeleton and spokes. Coordinates are LPS millimetres, like the surface meshes.
///
/// medial.json:
/// {
///   "format": "medspring-medial", "version": 1, "space": "LPS", "units": "mm",
///   "settings": {"atoms", "spokes", "theta_deg", "cap_spokes", "grid_mm"},
///   "skeleton": {"nodes": [{"id", "position", "radius", "degree"}],
///                "branches": [{"id", "from", "to", "length", "points": [[x, y, z]...], "radius":
///                [...]}]},
///   "atoms": [{"id", "kind": "end" | "junction" | "interior", "position", "radius",
///              "direction", "reference", "axes": [direction, reference, direction x reference],
///              "branch", "arc_mm",
///              "spokes": [{"direction", "length", "boundary", "cap", "hit"}]}],
///   "atom_edges": [[a, b], ...],
///   "metrics": {...}   (optional)
/// }

#include <nlohmann/json.hpp>
#include <string>

#include "medspring/medial/medial_rep.hpp"
#include "medspring/mesh/io/vtk_polydata.hpp"

namespace medspring {

/// @brief The JSON document for `rep` (settings from `options`).
nlohmann::json medial_to_json(const MedialRep& rep, const MedialOptions& options);

/// @brief Reads a medial.json document; `name` appears in error messages.
/// @throws InputError naming the field that is missing or malformed
MedialRep medial_from_json(const nlohmann::json& doc, const std::string& name);

/// @brief One polyline per skeleton branch, with the radius as point data.
PolyData skeleton_polydata(const MedialRep& rep);

/// @brief One line per spoke, atom to implied boundary; cell data: atom id, length, cap.
PolyData spokes_polydata(const MedialRep& rep);

}  // namespace medspring
