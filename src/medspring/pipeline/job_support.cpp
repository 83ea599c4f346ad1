#include "medspring/pipeline/job_support.hpp"

#include <chrono>
#include <cmath>
#include <sstream>

#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"
#include "medspring/image/mask_ops.hpp"
#include "medspring/image/volume_io.hpp"
#include "medspring/mesh/io/mesh_io.hpp"
#include "medspring/mesh/repair.hpp"
#include "medspring/mesh/topology.hpp"

namespace medspring {

namespace {

// An error that lists a label map's ids stops here: a map of a hundred organs is not read out.
constexpr size_t kLabelsListed = 40;

}  // namespace

TriMesh read_closed_surface(const std::string& path, bool repair, const std::string& flag) {
  MeshReadInfo info;
  TriMesh surface = read_mesh(path, &info);
  if (const std::string bad = validate_indices(surface); !bad.empty()) throw InputError(path, bad);
  if (repair) {
    const RepairReport r = repair_surface(surface);
    logger().info("{}: {}", path, r.summary());
  }
  const TopologyReport t = check_topology(surface);
  if (!t.closed || !t.manifold || !t.oriented)
    throw InputError(path, describe_surface_defects(surface) +
                               "; expected a closed, oriented 2-manifold surface" +
                               (repair ? std::string(" (repair could not make it one)")
                                       : " (" + flag +
                                             " welds coincident vertices, drops stray faces, "
                                             "orients the faces and closes holes)"));
  if (t.components > 1)
    throw InputError(path, "has " + std::to_string(t.components) +
                               " separate pieces; expected the surface of one organ (" + flag +
                               " keeps the largest)");
  if (!t.outward) {
    flip_orientation(surface);  // a consistent surface turned inside out: the same organ
    logger().info("{}: its normals pointed inward; turned outward", path);
  }
  return surface;
}

Mask read_organ_voxels(const std::string& path, int label) {
  const ImageF image = read_volume(path);
  for (float v : image.data)
    if (std::abs(v - std::round(v)) > 1e-3)
      throw InputError(path,
                       "holds non-integer values; expected a binary mask (0 and 1) or a label map");
  const std::vector<int> ids = label_ids(image);
  Mask m;
  if (label >= 0) {
    m = select_label(image, label);
    if (count_set(m) == 0) {
      std::string present;
      for (size_t i = 0; i < ids.size() && i < kLabelsListed; ++i)
        present += (i ? " " : "") + std::to_string(ids[i]);
      if (ids.size() > kLabelsListed) present += " ...";
      throw InputError("--label " + std::to_string(label),
                       "is absent from " + path + "; it holds " +
                           (ids.empty() ? std::string("no labels") : "labels " + present));
    }
    return m;
  }
  if (ids.size() > 1)
    throw InputError(path, "is not binary: it holds " + std::to_string(ids.size()) +
                               " labels; expected a mask of one organ, or a label map with "
                               "--label N to pick one");
  m = Mask(image.geometry, 0);
  for (size_t i = 0; i < m.data.size(); ++i) m.data[i] = image.data[i] != 0;
  if (count_set(m) == 0) throw InputError(path, "is empty; expected the organ's voxels set");
  return m;
}

Vec3 parse_vec3(const std::string& text, const std::string& flag) {
  std::string t = text;
  for (char& c : t)
    if (c == ',' || c == ';') c = ' ';
  std::istringstream in(t);
  Vec3 v;
  std::string rest;
  if (!(in >> v.x() >> v.y() >> v.z()) || (in >> rest) || !v.allFinite())
    throw InputError(flag + " " + text, "expected three numbers like 12.5,-30,44");
  return v;
}

std::vector<int> parse_int_list(const std::string& text, const std::string& flag) {
  std::string t = text;
  for (char& c : t)
    if (c == ',') c = ' ';
  std::istringstream in(t);
  std::vector<int> out;
  std::string word;
  while (in >> word) {
    try {
      size_t used = 0;
      const int v = std::stoi(word, &used);
      if (used != word.size() || v < 0) throw std::invalid_argument(word);
      out.push_back(v);
    } catch (const std::exception&) {
      throw InputError(
          flag + " " + text,
          "expected non-negative whole numbers separated by commas, like 0,50,100,150");
    }
  }
  return out;
}

Vec3 SeedText::resolve(const ImageGeometry& grid, std::string& name) const {
  const int given_count = !ras.empty() + !lps.empty() + !voxel.empty();
  if (given_count == 0)
    throw InputError("seed", "missing; give one of --seed-ras, --seed-lps or --seed-voxel");
  if (given_count > 1)
    throw InputError("seed",
                     "given more than once; use only one of --seed-ras, --seed-lps, --seed-voxel");
  if (!ras.empty()) {
    name = "--seed-ras " + ras;
    return ras_to_lps(parse_vec3(ras, "--seed-ras"));
  }
  if (!lps.empty()) {
    name = "--seed-lps " + lps;
    return parse_vec3(lps, "--seed-lps");
  }
  name = "--seed-voxel " + voxel;
  return grid.index_to_lps(parse_vec3(voxel, "--seed-voxel"));
}

nlohmann::json to_json(const Vec3& v) {
  auto r = [](double x) { return std::round(x * 1000.0) / 1000.0; };
  return nlohmann::json::array({r(v.x()), r(v.y()), r(v.z())});
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace medspring
