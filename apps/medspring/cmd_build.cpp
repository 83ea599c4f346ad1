#include <cstdio>
#include <filesystem>

#include "cli_common.hpp"
#include "medspring/core/error.hpp"
#include "medspring/core/json_read.hpp"
#include "medspring/core/log.hpp"
#include "medspring/core/version.hpp"
#include "medspring/hybrid/hybrid_model.hpp"
#include "medspring/medial/medial_io.hpp"
#include "medspring/model/model_io.hpp"

namespace medspring::cli {

Command register_build(CLI::App& app) {
  auto a = std::make_shared<BuildJob>();
  CLI::App* sub = app.add_subcommand(
      "build",
      "The hybrid model: surface mass-spring system tied to the medial atoms by their spokes");
  sub->add_option("--surface", a->surface,
                  "Closed surface mesh (.ply, .obj, .stl, .vtp; LPS mm unless its header says "
                  "RAS): segment's surface.ply, or one exported from 3D Slicer")
      ->required();
  sub->add_option("--medial", a->medial,
                  "medial.json from `medspring medial` (default: made from the surface with "
                  "medial's defaults)");
  sub->add_flag("--repair", a->repair,
                "Repair an open or non-manifold surface first: weld coincident vertices, drop "
                "stray faces, orient the faces, close holes");
  sub->add_option("--out", a->out, "Model file to write (model.json)")->required();
  sub->add_flag("--surface-only", a->surface_only,
                "The surface model alone, without atoms and spokes (the paper's baseline)");
  auto& s = a->hybrid.surface;
  sub->add_option("--mass", s.total_mass_kg, "Organ mass (kg)")->capture_default_str();
  sub->add_option("--k-structural", s.structural.stiffness,
                  "Structural (edge) spring stiffness (N/m)")
      ->capture_default_str();
  sub->add_option("--c-structural", s.structural.damping, "Structural spring damping (N s/m)")
      ->capture_default_str();
  sub->add_option("--k-angular", s.angular.stiffness, "Angular spring stiffness (N/m)")
      ->capture_default_str();
  sub->add_option("--c-angular", s.angular.damping, "Angular spring damping (N s/m)")
      ->capture_default_str();
  sub->add_option("--k-return", s.return_springs.stiffness, "Return spring stiffness (N/m)")
      ->capture_default_str();
  sub->add_option("--k-skeleton", a->hybrid.skeleton.stiffness, "Skeleton spring stiffness (N/m)")
      ->capture_default_str();
  sub->add_option("--c-skeleton", a->hybrid.skeleton.damping, "Skeleton spring damping (N s/m)")
      ->capture_default_str();
  sub->add_option("--k-tie,--k-spoke", a->hybrid.ties.stiffness,
                  "Tie (atom to surface point) stiffness (N/m); --k-spoke is its older name")
      ->capture_default_str();
  sub->add_option("--c-tie,--c-spoke", a->hybrid.ties.damping,
                  "Tie damping (N s/m); --c-spoke is its older name")
      ->capture_default_str();
  sub->add_option("--interior-mass", a->hybrid.interior_mass_fraction,
                  "Share of the mass on the atoms")
      ->capture_default_str();
  sub->add_option(
         "--ties-per-point", a->hybrid.ties_per_point,
         "Atoms each surface point is tied to (0: the paper's spokes only, one point per spoke)")
      ->capture_default_str();
  sub->add_flag("--no-skeleton-bending{false}", a->hybrid.skeleton_bending,
                "No angular springs along the skeleton (the paper's model)");
  sub->add_flag("--no-oriented-ties{false},--no-oriented-spokes{false}", a->hybrid.oriented_ties,
                "Spokes keep only their lengths, not their directions (the paper's model)");
  sub->add_option("--bulk-modulus", a->hybrid.volume_modulus,
                  "Bulk modulus (Pa) of the enclosed volume: the filled organ resists a change of "
                  "volume (0: none, the paper's model)")
      ->capture_default_str();
  return {sub, [a] { std::printf("%s\n", run_build(*a).report.dump(2).c_str()); }};
}

}  // namespace medspring::cli
