#include <cstdio>
#include <filesystem>

#include "cli_common.hpp"
#include "medspring/core/error.hpp"
#include "medspring/image/volume_io.hpp"
#include "medspring/mesh/io/mesh_io.hpp"
#include "medspring/mesh/quality.hpp"
#include "medspring/mesh/self_intersection.hpp"
#include "medspring/mesh/topology.hpp"

namespace medspring::cli {

namespace {

nlohmann::json mesh_info(const std::string& path) {
  MeshReadInfo ri;
  const TriMesh m = read_mesh(path, &ri);
  const TopologyReport t = check_topology(m);
  const MeshQuality q = measure_quality(m);
  Vec3 lo, hi;
  bounding_box(m, lo, hi);
  return {{"file", path},
          {"kind", "mesh"},
          {"space_in_file", ri.converted_from_ras ? "RAS (converted to LPS)" : "LPS"},
          {"vertices", t.vertices},
          {"faces", t.faces},
          {"edges", t.edges},
          {"closed", t.closed},
          {"manifold", t.manifold},
          {"oriented", t.oriented},
          {"outward", t.outward},
          {"genus", t.genus},
          {"components", t.components},
          {"boundary_edges", t.boundary_edges},
          {"self_intersections", count_self_intersections(m)},
          {"volume_ml", signed_volume(m) / 1000.0},
          {"area_mm2", surface_area(m)},
          {"edge_length_mean_mm", q.edge_mean},
          {"edge_length_cv", q.edge_cv},
          {"valence6_fraction", q.valence6_fraction},
          {"min_angle_deg", q.min_angle_deg},
          {"bounds_lps_mm", {to_json(lo), to_json(hi)}},
          {"problems", t.problems()}};
}

nlohmann::json volume_info(const std::string& path) {
  const VolumeInfo v = read_volume_info(path);
  const ImageGeometry& g = v.geometry;
  nlohmann::json d = nlohmann::json::array();
  for (int r = 0; r < 3; ++r)
    d.push_back({g.direction(r, 0), g.direction(r, 1), g.direction(r, 2)});
  const Vec3 c =
      g.index_to_lps(Vec3(0.5 * (g.size[0] - 1), 0.5 * (g.size[1] - 1), 0.5 * (g.size[2] - 1)));
  return {{"file", path},
          {"kind", "volume"},
          {"format", v.format},
          {"pixel_type", v.pixel_type},
          {"size", g.size},
          {"spacing_mm", to_json(g.spacing_mm)},
          {"origin_lps_mm", to_json(g.origin_mm)},
          {"direction", d},
          {"center_lps_mm", to_json(c)},
          {"center_ras_mm", to_json(lps_to_ras(c))}};
}

}  // namespace

Command register_info(CLI::App& app) {
  auto path = std::make_shared<std::string>();
  CLI::App* sub = app.add_subcommand(
      "info", "Describe a volume (header, geometry) or a mesh (topology, quality) as JSON");
  sub->add_option("file", *path,
                  "Volume (.nii.gz, .nrrd, .mha, DICOM folder) or mesh (.ply, .obj, .stl, .vtp)")
      ->required();
  return {sub, [path] {
            std::string ext = std::filesystem::path(*path).extension().string();
            for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
            const bool is_mesh = ext == ".ply" || ext == ".obj" || ext == ".stl" || ext == ".vtp";
            std::printf("%s\n", (is_mesh ? mesh_info(*path) : volume_info(*path)).dump(2).c_str());
          }};
}

}  // namespace medspring::cli
