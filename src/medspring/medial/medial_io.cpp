#include "medspring/medial/medial_io.hpp"

#include "medspring/core/error.hpp"
#include "medspring/core/json_read.hpp"

namespace medspring {

using json::field;
using json::read_index;
using json::read_number;
using json::read_vec;
using json::vec;

namespace {

const char* kind_name(AtomKind k) {
  switch (k) {
    case AtomKind::End:
      return "end";
    case AtomKind::Junction:
      return "junction";
    case AtomKind::Interior:
      return "interior";
  }
  return "interior";
}

}  // namespace

nlohmann::json medial_to_json(const MedialRep& rep, const MedialOptions& o) {
  nlohmann::json j;
  j["format"] = "medspring-medial";
  j["version"] = 1;
  j["space"] = "LPS";
  j["units"] = "mm";
  j["settings"] = {{"atoms", o.atoms},
                   {"spokes", o.spokes},
                   {"theta_deg", o.theta_deg},
                   {"cap_spokes", o.cap_spokes},
                   {"grid_mm", rep.report.grid_mm}};
  const std::vector<int> deg = rep.skeleton.degrees();
  nlohmann::json nodes = nlohmann::json::array(), branches = nlohmann::json::array();
  for (size_t n = 0; n < rep.skeleton.nodes.size(); ++n)
    nodes.push_back({{"id", n},
                     {"position", vec(rep.skeleton.nodes[n])},
                     {"radius", rep.skeleton.node_radius[n]},
                     {"degree", deg[n]}});
  for (size_t b = 0; b < rep.skeleton.branches.size(); ++b) {
    const auto& br = rep.skeleton.branches[b];
    nlohmann::json pts = nlohmann::json::array();
    for (const Vec3& p : br.points) pts.push_back(vec(p));
    branches.push_back({{"id", b},
                        {"from", br.from},
                        {"to", br.to},
                        {"length", br.length()},
                        {"points", pts},
                        {"radius", br.radius}});
  }
  j["skeleton"] = {{"nodes", nodes}, {"branches", branches}};
  nlohmann::json atoms = nlohmann::json::array();
  for (size_t a = 0; a < rep.atoms.size(); ++a) {
    const MedialAtom& at = rep.atoms[a];
    nlohmann::json spokes = nlohmann::json::array();
    for (const Spoke& s : at.spokes)
      spokes.push_back({{"direction", vec(s.direction)},
                        {"length", s.length},
                        {"boundary", vec(s.boundary)},
                        {"cap", s.cap},
                        {"hit", s.hit}});
    atoms.push_back(
        {{"id", a},
         {"kind", kind_name(at.kind)},
         {"position", vec(at.position)},
         {"radius", at.radius},
         {"direction", vec(at.direction)},
         {"reference", vec(at.reference)},
         {"axes", {vec(at.direction), vec(at.reference), vec(at.direction.cross(at.reference))}},
         {"branch", at.branch},
         {"arc_mm", at.arc_mm},
         {"spokes", spokes}});
  }
  j["atoms"] = atoms;
  j["atom_edges"] = rep.atom_edges;
  return j;
}

namespace {

SkeletonGraph read_skeleton(const nlohmann::json& doc, const std::string& name) {
  SkeletonGraph g;
  const auto& sk = field(doc, "skeleton", name);
  const auto& nodes = field(sk, "nodes", name + ": skeleton");
  if (!nodes.is_array()) throw InputError(name + ": skeleton.nodes", "expected an array");
  for (size_t n = 0; n < nodes.size(); ++n) {
    const std::string where = name + ": skeleton.nodes[" + std::to_string(n) + "]";
    g.nodes.push_back(read_vec(field(nodes[n], "position", where), where + ".position"));
    g.node_radius.push_back(read_number(field(nodes[n], "radius", where), where + ".radius"));
  }
  const auto& branches = field(sk, "branches", name + ": skeleton");
  if (!branches.is_array()) throw InputError(name + ": skeleton.branches", "expected an array");
  const int nn = static_cast<int>(g.nodes.size());
  for (size_t b = 0; b < branches.size(); ++b) {
    const std::string where = name + ": skeleton.branches[" + std::to_string(b) + "]";
    SkeletonBranch br;
    br.from = read_index(field(branches[b], "from", where), where + ".from", nn);
    br.to = read_index(field(branches[b], "to", where), where + ".to", nn);
    const auto& pts = field(branches[b], "points", where);
    const auto& rad = field(branches[b], "radius", where);
    if (!pts.is_array() || !rad.is_array() || pts.size() != rad.size() || pts.size() < 2)
      throw InputError(where, "expected matching \"points\" and \"radius\" arrays of at least 2");
    for (size_t k = 0; k < pts.size(); ++k) {
      br.points.push_back(read_vec(pts[k], where + ".points[" + std::to_string(k) + "]"));
      br.radius.push_back(read_number(rad[k], where + ".radius[" + std::to_string(k) + "]"));
    }
    g.branches.push_back(std::move(br));
  }
  return g;
}

Spoke read_spoke(const nlohmann::json& j, const std::string& where) {
  Spoke sp;
  sp.direction = read_vec(field(j, "direction", where), where + ".direction");
  sp.length = read_number(field(j, "length", where), where + ".length");
  if (sp.length < 0) throw InputError(where + ".length", "expected a length >= 0");
  sp.boundary = read_vec(field(j, "boundary", where), where + ".boundary");
  auto flag = [&](const char* key, bool fallback) {
    if (!j.contains(key)) return fallback;
    if (!j[key].is_boolean()) throw InputError(where + "." + key, "expected true or false");
    return j[key].get<bool>();
  };
  sp.cap = flag("cap", false);
  sp.hit = flag("hit", true);
  return sp;
}

MedialAtom read_atom(const nlohmann::json& j, const std::string& where) {
  MedialAtom at;
  at.position = read_vec(field(j, "position", where), where + ".position");
  at.radius = read_number(field(j, "radius", where), where + ".radius");
  at.direction = read_vec(field(j, "direction", where), where + ".direction");
  at.reference = read_vec(field(j, "reference", where), where + ".reference");
  if (std::abs(at.direction.norm() - 1) > 1e-3 || std::abs(at.reference.norm() - 1) > 1e-3)
    throw InputError(where, "direction and reference must be unit vectors");
  const std::string kind = json::read_string(j, "kind", where, "interior");
  at.kind = kind == "end"        ? AtomKind::End
            : kind == "junction" ? AtomKind::Junction
                                 : AtomKind::Interior;
  const auto& spokes = field(j, "spokes", where);
  if (!spokes.is_array()) throw InputError(where + ".spokes", "expected an array");
  for (size_t s = 0; s < spokes.size(); ++s)
    at.spokes.push_back(read_spoke(spokes[s], where + ".spokes[" + std::to_string(s) + "]"));
  return at;
}

std::vector<std::array<int, 2>> read_atom_edges(const nlohmann::json& doc, const std::string& name,
                                                int atoms) {
  std::vector<std::array<int, 2>> out;
  if (!doc.contains("atom_edges")) return out;
  const auto& edges = doc["atom_edges"];
  if (!edges.is_array()) throw InputError(name + ": atom_edges", "expected an array of pairs");
  for (size_t e = 0; e < edges.size(); ++e) {
    const std::string where = name + ": atom_edges[" + std::to_string(e) + "]";
    if (!edges[e].is_array() || edges[e].size() != 2)
      throw InputError(where, "expected a pair of atom ids");
    out.push_back({read_index(edges[e][0], where, atoms), read_index(edges[e][1], where, atoms)});
  }
  return out;
}

}  // namespace

MedialRep medial_from_json(const nlohmann::json& doc, const std::string& name) {
  json::require_format(doc, name, "medspring-medial", "a medial representation");
  MedialRep rep;
  rep.skeleton = read_skeleton(doc, name);
  const auto& atoms = field(doc, "atoms", name);
  if (!atoms.is_array() || atoms.empty())
    throw InputError(name + ": atoms", "expected a non-empty array");
  for (size_t a = 0; a < atoms.size(); ++a)
    rep.atoms.push_back(read_atom(atoms[a], name + ": atoms[" + std::to_string(a) + "]"));
  rep.atom_edges = read_atom_edges(doc, name, static_cast<int>(rep.atoms.size()));
  return rep;
}

PolyData skeleton_polydata(const MedialRep& rep) {
  PolyData d;
  DataArray radius{"radius_mm", 1, {}};
  for (const auto& b : rep.skeleton.branches) {
    std::vector<int> line;
    for (size_t k = 0; k < b.points.size(); ++k) {
      line.push_back(static_cast<int>(d.points.size()));
      d.points.push_back(b.points[k]);
      radius.values.push_back(b.radius[k]);
    }
    d.lines.push_back(line);
  }
  d.point_data.push_back(radius);
  d.comment = "skeleton branches";
  return d;
}

PolyData spokes_polydata(const MedialRep& rep) {
  PolyData d;
  DataArray atom{"atom", 1, {}}, length{"length_mm", 1, {}}, cap{"cap", 1, {}};
  for (size_t a = 0; a < rep.atoms.size(); ++a)
    for (const Spoke& s : rep.atoms[a].spokes) {
      const int i = static_cast<int>(d.points.size());
      d.points.push_back(rep.atoms[a].position);
      d.points.push_back(s.boundary);
      d.lines.push_back({i, i + 1});
      atom.values.push_back(static_cast<double>(a));
      length.values.push_back(s.length);
      cap.values.push_back(s.cap ? 1.0 : 0.0);
    }
  d.cell_data = {atom, length, cap};
  d.comment = "spokes from atom to implied boundary";
  return d;
}

}  // namespace medspring
