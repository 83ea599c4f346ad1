// Writes the seed corpora of the fuzz targets (fuzz/corpus/<target>/) with the project's own
// writers: small valid files, a few of each kind. Run it from the repository root after a change
// to a file format:  build-fuzz/bin/fuzz_make_seeds fuzz/corpus
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "medspring/core/log.hpp"
#include "medspring/image/volume_io.hpp"
#include "medspring/medial/medial_io.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/mesh/io/mesh_io.hpp"
#include "medspring/model/model_io.hpp"
#include "medspring/model/surface_model.hpp"
#include "medspring/scenario/scenario.hpp"

namespace fs = std::filesystem;
using namespace medspring;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void put(const fs::path& dir, const std::string& name, const std::string& bytes) {
  fs::create_directories(dir);
  std::ofstream(dir / name, std::ios::binary) << bytes;
}

// fuzz_volume's input: a byte choosing the format, then the file (see fuzz_volume.cpp).
void volume_seeds(const fs::path& dir) {
  ImageF img;
  img.geometry.size = {4, 4, 4};
  img.geometry.spacing_mm = Vec3(1.5, 1.5, 3);
  img.geometry.origin_mm = Vec3(-10, 20, 30);
  img.data.resize(64);
  for (size_t i = 0; i < img.data.size(); ++i) img.data[i] = static_cast<float>(i * 10) - 300;
  Mask mask;
  mask.geometry = img.geometry;
  mask.data.assign(64, 0);
  for (size_t i = 20; i < 44; ++i) mask.data[i] = 1;
  const fs::path tmp = fs::temp_directory_path() / "medspring-fuzz-seeds";
  fs::create_directories(tmp);
  write_volume(tmp / "a.nii", img);
  write_volume(tmp / "f.nii", img, true);
  write_mask(tmp / "m.nii", mask);
  write_volume(tmp / "a.nii.gz", img);
  write_volume(tmp / "a.mha", img);
  write_volume(tmp / "a.nrrd", img);
  write_mask(tmp / "m.nrrd", mask);
  put(dir, "int16.nii", '\0' + slurp(tmp / "a.nii"));
  put(dir, "float.nii", '\0' + slurp(tmp / "f.nii"));
  put(dir, "mask.nii", '\0' + slurp(tmp / "m.nii"));
  put(dir, "int16-gz-inside.nii", '\1' + slurp(tmp / "a.nii"));
  put(dir, "int16.nii.gz", '\2' + slurp(tmp / "a.nii.gz"));
  put(dir, "int16-zlib.mha", '\3' + slurp(tmp / "a.mha"));
  put(dir, "int16-gzip.nrrd", '\4' + slurp(tmp / "a.nrrd"));
  put(dir, "mask-gzip.nrrd", '\4' + slurp(tmp / "m.nrrd"));
  // Uncompressed MetaImage and NRRD, written by hand: the writers above always compress.
  std::string raw(64, '\0');
  for (int i = 0; i < 64; ++i) raw[i] = static_cast<char>(i);
  put(dir, "uchar-raw.mha",
      '\3' +
          std::string("ObjectType = Image\nNDims = 3\nDimSize = 4 4 4\nElementSpacing = 1 1 2\n"
                      "Offset = 0 0 0\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n") +
          raw);
  put(dir, "uchar-raw.nrrd",
      '\4' +
          std::string("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 4\nspacings: 1 1 2\n"
                      "encoding: raw\n\n") +
          raw);
  fs::remove_all(tmp);
}

void mesh_seeds(const fs::path& root) {
  const TriMesh ball = make_icosphere(0, 10.0);
  TriMesh quad;  // a polygon fan and a RAS header, the readers' other paths
  quad.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0)};
  quad.faces = {{0, 1, 2}, {0, 2, 3}};
  const std::pair<MeshFormat, const char*> formats[] = {{MeshFormat::Obj, "obj"},
                                                        {MeshFormat::Ply, "ply"},
                                                        {MeshFormat::Stl, "stl"},
                                                        {MeshFormat::Vtp, "vtp"}};
  for (const auto& [format, ext] : formats) {
    const fs::path dir = root / (std::string("fuzz_mesh_") + ext);
    for (bool binary : {true, false}) {
      MeshWriteOptions o;
      o.binary = binary;
      std::ostringstream out(std::ios::binary);
      write_mesh(out, format, ball, o);
      put(dir, std::string("ball-") + (binary ? "binary." : "ascii.") + ext, out.str());
      std::ostringstream q(std::ios::binary);
      o.comment = "SPACE=RAS";
      write_mesh(q, format, quad, o);
      put(dir, std::string("quad-ras-") + (binary ? "binary." : "ascii.") + ext, q.str());
    }
  }
  put(root / "fuzz_mesh_obj", "fan.obj",
      "# SPACE=RAS\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nf 1/1 2//1 3/1/1 -1\n");
  put(root / "fuzz_mesh_ply", "fan-big-endian.ply",
      std::string("ply\nformat binary_big_endian 1.0\nelement vertex 4\nproperty float x\nproperty "
                  "float y\nproperty float z\n"
                  "element face 1\nproperty list uchar int vertex_indices\nend_header\n") +
          std::string(
              "\0\0\0\0\0\0\0\0\0\0\0\0\x3f\x80\0\0\0\0\0\0\0\0\0\0\x3f\x80\0\0\x3f\x80\0\0\0\0\0\0"
              "\0\0\0\0\x3f\x80\0\0\0\0\0\0\x04\0\0\0\0\0\0\0\x01\0\0\0\x02\0\0\0\x03",
              65));
}

SpringModel small_model() {
  return build_surface_model(make_icosphere(0, 0.02));
}

void model_seeds(const fs::path& dir) {
  const SpringModel m = small_model();
  put(dir, "icosahedron.json", model_to_json(m).dump(1));
  put(dir, "minimal.json",
      R"({"format": "medspring-model", "version": 1, "damper_mode": "isotropic",
 "points": {"count": 3, "surface_points": 3, "rest_positions": [[0,0,0],[0.01,0,0],[0,0.01,0]],
            "mass": [0.001, 0.001, 0.001], "point_damping": [0, 0, 0]},
 "surface_faces": [[0, 1, 2]], "frames": 1,
 "families": {"structural": {"stiffness": 10, "damping": 0.1,
   "springs": {"points": [[0, 1], [1, 2], [2]], "weights": [[1, -1], [1, -1], [1]], "rest": [0.01, 0.014, 0],
               "offset": [[0,0,0],[0,0,0],[0,0,0]], "scale": [1, 2, 0.5], "frame": [-1, 0, -1]}}}}
)");
}

void medial_seeds(const fs::path& dir) {
  MedialRep rep;
  rep.skeleton.nodes = {Vec3(0, 0, -20), Vec3(0, 0, 20)};
  rep.skeleton.node_radius = {5, 5};
  SkeletonBranch b;
  b.from = 0;
  b.to = 1;
  b.points = {Vec3(0, 0, -20), Vec3(0, 0, 0), Vec3(0, 0, 20)};
  b.radius = {5, 10, 5};
  rep.skeleton.branches = {b};
  for (int a = 0; a < 3; ++a) {
    MedialAtom at;
    at.position = Vec3(0, 0, -20 + 20 * a);
    at.radius = a == 1 ? 10 : 5;
    at.direction = Vec3::UnitZ();
    at.reference = Vec3::UnitX();
    at.branch = 0;
    at.arc_mm = 20 * a;
    at.kind = a == 1 ? AtomKind::Interior : AtomKind::End;
    for (int s = 0; s < 4; ++s) {
      Spoke sp;
      sp.direction = Vec3(std::cos(s * M_PI / 2), std::sin(s * M_PI / 2), 0);
      sp.length = at.radius;
      sp.boundary = at.position + sp.length * sp.direction;
      sp.cap = s == 3;
      sp.hit = s != 2;
      at.spokes.push_back(sp);
    }
    rep.atoms.push_back(at);
  }
  rep.atom_edges = {{0, 1}, {1, 2}};
  put(dir, "capsule.json", medial_to_json(rep, MedialOptions{}).dump(1));
}

void scenario_seeds(const fs::path& dir) {
  const SpringModel m = small_model();
  // global-force is left out: sizing its force runs the solver, which the fuzz build need not hold.
  for (const std::string& name : preset_names())
    if (name != "global-force")
      put(dir, name + ".json", scenario_to_json(make_preset(name, m)).dump(1));
  put(dir, "hand.json",
      R"({"format": "medspring-scenario", "version": 1, "name": "hand", "duration_s": 0.5,
 "solver": {"kind": "implicit", "global_step": "direct", "iterations": 3, "dt_s": 0.002, "threads": 1},
 "gravity": [0, 0, -9.81],
 "actions": [
  {"type": "force", "region": {"points": [0, 1, 2]}, "force_n": [0, 0, -1], "start_s": 0, "end_s": 0.2, "ramp_s": 0.1},
  {"type": "force", "region": {"pole": "left", "radius_mm": 8, "falloff": "plateau"}, "force_n": [1, 0, 0]},
  {"type": "grasp", "region": {"center_mm": [0, 0, 20], "radius_mm": 5, "falloff": "none"}, "start_s": 0.1,
   "path": [{"t_s": 0.1, "offset_mm": [0, 0, 0]}, {"t_s": 0.3, "offset_mm": [0, 0, 5]}]},
  {"type": "release", "at_s": 0.4, "of": 2},
  {"type": "probe", "radius_mm": 3, "start_s": 0, "end_s": 0.5,
   "path": [{"t_s": 0, "center_mm": [0, -30, 0]}, {"t_s": 0.5, "center_mm": [0, -15, 0]}]}]}
)");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_make_seeds <corpus folder>\n";
    return 2;
  }
  set_log_level("off");
  const fs::path root = argv[1];
  volume_seeds(root / "fuzz_volume");
  mesh_seeds(root);
  model_seeds(root / "fuzz_model");
  medial_seeds(root / "fuzz_medial");
  scenario_seeds(root / "fuzz_scenario");
  std::cout << "seeds written to " << root << "\n";
  return 0;
}
