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

namespace {

// The model's choices as given on the command line: each applies over the preset (the
// defaults, or the paper's with --paper) only where it was given.
struct ModelChoices {
  bool paper = false;
  int ties_per_point = 0;
  bool oriented_ties = false, skeleton_bending = false, atom_return_springs = false;
  double volume_modulus = 0;
  std::string damper_mode;
  CLI::Option *ties = nullptr, *oriented = nullptr, *bending = nullptr, *returns = nullptr,
              *bulk = nullptr, *dampers = nullptr;
};

void add_choices(CLI::App* sub, ModelChoices& c) {
  sub->add_flag("--paper", c.paper,
                "The paper's model exactly: no further ties (--ties-per-point 0), ties that keep "
                "only their lengths, no skeleton bending, no volume term, no atom return "
                "springs, every damper along its spring in every solver; the flags below switch "
                "single choices back on");
  c.ties = sub->add_option("--ties-per-point", c.ties_per_point,
                           "Atoms each surface point is tied to (0: the paper's spokes only, one "
                           "point per spoke; default 2)");
  c.oriented =
      sub->add_flag("--oriented-ties,!--no-oriented-ties,!--no-oriented-spokes", c.oriented_ties,
                    "Each atom's ties turn as one cluster (default), or keep only their "
                    "lengths (the paper's); --no-oriented-spokes is the older name");
  c.bending = sub->add_flag("--skeleton-bending,!--no-skeleton-bending", c.skeleton_bending,
                            "Angular springs along the skeleton (default), or none (the paper's)");
  c.returns =
      sub->add_flag("--atom-return-springs,!--no-atom-return-springs", c.atom_return_springs,
                    "Return springs on the atoms (default), or none (the paper's)");
  c.bulk = sub->add_option("--bulk-modulus", c.volume_modulus,
                           "Bulk modulus (Pa) of the enclosed volume: the filled organ resists a "
                           "change of volume (0: none, the paper's; default 16667 for the hybrid, "
                           "0 for --surface-only)");
  c.dampers = sub->add_option("--damper-mode", c.damper_mode,
                              "along-spring (default: isotropic in the projective solver), "
                              "isotropic, or along-spring-everywhere (the paper's, --paper)");
}

// The preset with the choices given on top; `job` holds the surface and interior parameters.
void apply_choices(const ModelChoices& c, BuildJob& job) {
  HybridOptions h = c.paper ? HybridOptions::paper() : HybridOptions{};
  const DamperMode preset_dampers = h.surface.damper_mode;
  h.surface = job.hybrid.surface;
  h.surface.damper_mode = preset_dampers;
  h.skeleton = job.hybrid.skeleton;
  h.ties = job.hybrid.ties;
  h.interior_mass_fraction = job.hybrid.interior_mass_fraction;
  if (c.ties->count()) h.ties_per_point = c.ties_per_point;
  if (c.oriented->count()) h.oriented_ties = c.oriented_ties;
  if (c.bending->count()) h.skeleton_bending = c.skeleton_bending;
  if (c.returns->count()) h.atom_return_springs = c.atom_return_springs;
  if (c.bulk->count()) h.volume_modulus = c.volume_modulus;
  if (c.dampers->count()) h.surface.damper_mode = parse_damper_mode(c.damper_mode, "--damper-mode");
  job.surface_volume_modulus = c.bulk->count() ? c.volume_modulus : 0.0;
  job.hybrid = h;
}

}  // namespace

Command register_build(CLI::App& app) {
  auto a = std::make_shared<BuildJob>();
  auto c = std::make_shared<ModelChoices>();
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
  add_choices(sub, *c);
  return {sub, [a, c] {
            apply_choices(*c, *a);
            std::printf("%s\n", run_build(*a).report.dump(2).c_str());
          }};
}

}  // namespace medspring::cli
