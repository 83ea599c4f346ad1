#include "medspring/pipeline/job_support.hpp"

#include <chrono>
#include <cmath>
#include <sstream>

#include "medspring/core/error.hpp"
#include "medspring/mesh/io/mesh_io.hpp"
#include "medspring/mesh/topology.hpp"

namespace medspring {

TriMesh read_closed_surface(const std::string& path) {
  TriMesh surface = read_mesh(path);
  if (const std::string bad = validate_indices(surface); !bad.empty()) throw InputError(path, bad);
  const TopologyReport t = check_topology(surface);
  if (!t.closed || !t.manifold || !t.oriented)
    throw InputError(path, t.problems() + "; expected a closed, oriented 2-manifold surface");
  return surface;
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
