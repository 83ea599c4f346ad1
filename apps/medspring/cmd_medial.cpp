#include <chrono>
#include <cstdio>
#include <sstream>

#include "cli_common.hpp"
#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"
#include "medspring/core/staged_output.hpp"
#include "medspring/image/mask_ops.hpp"
#include "medspring/image/volume_io.hpp"
#include "medspring/medial/medial_io.hpp"
#include "medspring/mesh/io/vtk_polydata.hpp"
#include "medspring/segment/mesh_to_mask.hpp"
#include "medspring/segment/segment_volume.hpp"

namespace medspring::cli {

Command register_medial(CLI::App& app) {
  auto a = std::make_shared<MedialJob>();
  CLI::App* sub = app.add_subcommand(
      "medial", "Skeleton, medial atoms and spokes of an organ mask (the simplified m-rep)");
  sub->add_option("--mask", a->mask,
                  "Organ mask (or a label map with --label): .nii.gz, .nrrd, .mha");
  sub->add_option("--label", a->label, "Label id to take from a label map");
  sub->add_option("--surface", a->surface,
                  "Closed surface mesh (.ply, .obj, .stl, .vtp; LPS mm unless its header says "
                  "RAS) to cast spokes to (default: a balloon fitted to the mask); alone, it is "
                  "voxelised for the skeleton (docs/medial.md)");
  sub->add_flag("--repair", a->repair,
                "Repair an open or non-manifold surface first: weld coincident vertices, drop "
                "stray faces, orient the faces, close holes");
  sub->add_option("--atoms", a->medial.atoms,
                  "Atoms in total, ends and junctions included (at most one per skeleton grid "
                  "step)")
      ->capture_default_str();
  sub->add_option("--spokes", a->medial.spokes, "Spokes per atom (3 to 180)")
      ->capture_default_str();
  sub->add_option("--theta", a->medial.theta_deg, "Angle between spokes and the skeleton (degrees)")
      ->capture_default_str();
  sub->add_flag("--cap-spokes", a->medial.cap_spokes,
                "Add spokes at end atoms fanning toward the poles");
  sub->add_option("--prune-ratio", a->medial.skeleton.prune_ratio,
                  "Prune terminal branches shorter than this times the local radius")
      ->capture_default_str();
  sub->add_option(
         "--cover-scale", a->medial.skeleton.invalidate_scale,
         "A ridge path covers voxels within this times the radius of it (larger: fewer branches)")
      ->capture_default_str();
  sub->add_option("--out", a->out, "Output folder: medial.json, skeleton.vtp, spokes.vtp")
      ->required();
  // One of --mask and --surface is needed; run_medial() says so in medspring's own words.
  return {sub, [a] {
            const nlohmann::json metrics = run_medial(*a);
            std::printf("%s\n", metrics.dump(2).c_str());
          }};
}

}  // namespace medspring::cli
