#include "medspring/model/model_io.hpp"

#include <cmath>

#include "medspring/core/error.hpp"
#include "medspring/core/json_read.hpp"
#include "medspring/core/staged_output.hpp"

namespace medspring {

using json::field;
using json::read_index;
using json::read_number;
using json::read_vec;
using json::vec;

SpringFamily parse_family(const std::string& text, const std::string& where) {
  for (int f = 0; f < kSpringFamilies; ++f)
    if (text == family_name(static_cast<SpringFamily>(f))) return static_cast<SpringFamily>(f);
  if (text == "spoke") return SpringFamily::Tie;  // the ties' name before version 0.1's glossary
  throw InputError(where, "unknown spring family \"" + text +
                              "\"; expected structural, angular, return, skeleton or tie");
}

nlohmann::json springs_by_family(const SpringModel& m) {
  nlohmann::json by = nlohmann::json::object();
  for (int f = 0; f < kSpringFamilies; ++f)
    by[family_name(static_cast<SpringFamily>(f))] = m.count(static_cast<SpringFamily>(f));
  return by;
}

namespace {

nlohmann::json points_json(const SpringModel& m) {
  const int n = m.num_points();
  nlohmann::json pos = nlohmann::json::array(), mass = nlohmann::json::array(),
                 damp = nlohmann::json::array();
  for (int i = 0; i < n; ++i) {
    pos.push_back(vec(m.rest_positions.segment<3>(3 * i)));
    mass.push_back(m.mass[i]);
    damp.push_back(m.point_damping[i]);
  }
  return {{"count", n},
          {"surface_points", m.surface_points},
          {"rest_positions", pos},
          {"mass", mass},
          {"point_damping", damp}};
}

// One family's springs; each spring's share of the nominal values as "scale", or its own
// "stiffness" and "damping" where no single share describes both.
nlohmann::json springs_json(const std::vector<const Spring*>& springs,
                            const FamilyParameters& nominal) {
  nlohmann::json pts = nlohmann::json::array(), w = nlohmann::json::array(),
                 rest = nlohmann::json::array(), off = nlohmann::json::array(),
                 scale = nlohmann::json::array(), ks = nlohmann::json::array(),
                 cs = nlohmann::json::array(), cluster = nlohmann::json::array();
  bool any_offset = false, any_scale = false, scale_suffices = true, any_cluster = false;
  for (const Spring* s : springs) {
    nlohmann::json p = nlohmann::json::array(), ww = nlohmann::json::array();
    for (int k = 0; k < s->count; ++k) {
      p.push_back(s->points[k]);
      ww.push_back(s->weights[k]);
    }
    pts.push_back(p);
    w.push_back(ww);
    rest.push_back(s->rest);
    off.push_back(vec(s->offset));
    any_offset = any_offset || s->offset != Vec3::Zero();
    cluster.push_back(s->cluster);
    any_cluster = any_cluster || s->cluster >= 0;
    const double sk = nominal.stiffness > 0 ? s->stiffness / nominal.stiffness : 1.0;
    const double sc = nominal.damping > 0 ? s->damping / nominal.damping : 1.0;
    if (std::abs(sk - sc) > 1e-12 * std::max(1.0, std::abs(sk))) scale_suffices = false;
    any_scale = any_scale || sk != 1.0;
    scale.push_back(sk);
    ks.push_back(s->stiffness);
    cs.push_back(s->damping);
  }
  nlohmann::json sp = {{"points", pts}, {"weights", w}, {"rest", rest}};
  if (any_offset) sp["offset"] = off;
  if (any_cluster) sp["cluster"] = cluster;
  if (!scale_suffices) {
    sp["stiffness"] = ks;  // per-spring values that no single share describes
    sp["damping"] = cs;
  } else if (any_scale) {
    sp["scale"] = scale;
  }
  return sp;
}

nlohmann::json families_json(const SpringModel& m) {
  nlohmann::json families = nlohmann::json::object();
  for (int fam = 0; fam < kSpringFamilies; ++fam) {
    const SpringFamily family = static_cast<SpringFamily>(fam);
    FamilyParameters nominal = m.families[fam];
    std::vector<const Spring*> springs;
    for (const Spring& s : m.springs)
      if (s.family == family) springs.push_back(&s);
    if (springs.empty()) continue;
    // Without nominal values, the largest in the family serve.
    for (const Spring* s : springs) {
      if (m.families[fam].stiffness <= 0)
        nominal.stiffness = std::max(nominal.stiffness, s->stiffness);
      if (m.families[fam].damping <= 0) nominal.damping = std::max(nominal.damping, s->damping);
    }
    families[family_name(family)] = {{"stiffness", nominal.stiffness},
                                     {"damping", nominal.damping},
                                     {"springs", springs_json(springs, nominal)}};
  }
  return families;
}

}  // namespace

nlohmann::json model_to_json(const SpringModel& m, const nlohmann::json& provenance,
                             const nlohmann::json& report) {
  nlohmann::json doc;
  doc["format"] = "medspring-model";
  doc["version"] = 1;
  doc["units"] = "SI";
  doc["space"] = "LPS";
  doc["damper_mode"] = damper_mode_name(m.damper_mode);
  doc["points"] = points_json(m);
  nlohmann::json faces = nlohmann::json::array();
  for (const Face& f : m.surface_faces) faces.push_back({f[0], f[1], f[2]});
  doc["surface_faces"] = faces;
  doc["families"] = families_json(m);
  if (m.clusters > 0) doc["clusters"] = m.clusters;
  if (m.volume_modulus > 0) doc["volume"] = {{"modulus", m.volume_modulus}};
  doc["provenance"] = provenance;
  doc["report"] = report;
  return doc;
}

namespace {

void read_points(const nlohmann::json& doc, const std::string& name, SpringModel& m) {
  const nlohmann::json& points = field(doc, "points", name);
  const std::string pw = name + ": points";
  const nlohmann::json& pos = field(points, "rest_positions", pw);
  const nlohmann::json& mass = field(points, "mass", pw);
  if (!pos.is_array() || pos.empty())
    throw InputError(pw + ".rest_positions", "expected a non-empty array of [x, y, z]");
  const int n = static_cast<int>(pos.size());
  if (points.contains("count") && points["count"] != n)
    throw InputError(pw + ".count", "says " + points["count"].dump() + " but rest_positions has " +
                                        std::to_string(n));
  if (!mass.is_array() || static_cast<int>(mass.size()) != n)
    throw InputError(pw + ".mass", "expected one mass per point (" + std::to_string(n) + ")");
  m.rest_positions.resize(3 * n);
  m.mass.resize(n);
  m.point_damping = Eigen::VectorXd::Zero(n);
  const nlohmann::json* damp =
      points.contains("point_damping") ? &points["point_damping"] : nullptr;
  if (damp && (!damp->is_array() || static_cast<int>(damp->size()) != n))
    throw InputError(pw + ".point_damping",
                     "expected one value per point (" + std::to_string(n) + ")");
  for (int i = 0; i < n; ++i) {
    m.rest_positions.segment<3>(3 * i) =
        read_vec(pos[i], pw + ".rest_positions[" + std::to_string(i) + "]");
    m.mass[i] = read_number(mass[i], pw + ".mass[" + std::to_string(i) + "]");
    if (damp)
      m.point_damping[i] =
          read_number((*damp)[i], pw + ".point_damping[" + std::to_string(i) + "]");
  }
  const nlohmann::json& ns = field(points, "surface_points", pw);
  if (!ns.is_number_integer() || ns.get<long>() < 0 || ns.get<long>() > n)
    throw InputError(pw + ".surface_points",
                     "expected a whole number from 0 to " + std::to_string(n));
  m.surface_points = ns.get<int>();
}

void read_faces(const nlohmann::json& doc, const std::string& name, SpringModel& m) {
  if (!doc.contains("surface_faces")) return;
  const nlohmann::json& faces = doc["surface_faces"];
  if (!faces.is_array())
    throw InputError(name + ": surface_faces", "expected an array of [a, b, c]");
  for (size_t f = 0; f < faces.size(); ++f) {
    const std::string fw = name + ": surface_faces[" + std::to_string(f) + "]";
    if (!faces[f].is_array() || faces[f].size() != 3)
      throw InputError(fw, "expected three point ids");
    Face face;
    for (int k = 0; k < 3; ++k) face[k] = read_index(faces[f][k], fw, m.surface_points);
    m.surface_faces.push_back(face);
  }
}

void read_clusters(const nlohmann::json& doc, const std::string& name, SpringModel& m) {
  // "frames" (and a spring's "frame"): what files before version 0.1's glossary called clusters.
  const char* key = doc.contains("clusters") || !doc.contains("frames") ? "clusters" : "frames";
  if (!doc.contains(key)) return;
  const nlohmann::json& c = doc[key];
  if (!c.is_number_integer() || c.get<long long>() < 0 || c.get<long long>() > m.num_points())
    throw InputError(
        name + ": clusters",
        "is " + c.dump() + "; expected a count of spring clusters from 0 to the points");
  m.clusters = c.get<int>();
}

// One spring of a family's arrays, `s` its index.
struct SpringArrays {
  const nlohmann::json *points = nullptr, *weights = nullptr, *rest = nullptr;
  const nlohmann::json *offset = nullptr, *scale = nullptr, *stiffness = nullptr,
                       *damping = nullptr, *cluster = nullptr;
};

Spring read_spring(const SpringArrays& a, size_t s, const std::string& sw, SpringFamily family,
                   const FamilyParameters& nominal, const SpringModel& m) {
  const std::string at = "[" + std::to_string(s) + "]";
  const nlohmann::json &pts = (*a.points)[s], &w = (*a.weights)[s];
  if (!pts.is_array() || pts.empty() || pts.size() > 3 || !w.is_array() || w.size() != pts.size())
    throw InputError(sw + ".points" + at, "expected 1 to 3 point ids with as many weights");
  Spring spring;
  spring.family = family;
  spring.count = static_cast<int>(pts.size());
  for (int k = 0; k < spring.count; ++k) {
    spring.points[k] = read_index(pts[k], sw + ".points" + at, m.num_points());
    spring.weights[k] = read_number(w[k], sw + ".weights" + at);
  }
  spring.rest = read_number((*a.rest)[s], sw + ".rest" + at);
  if (a.offset) spring.offset = read_vec((*a.offset)[s], sw + ".offset" + at);
  const double share = a.scale ? read_number((*a.scale)[s], sw + ".scale" + at) : 1.0;
  spring.stiffness = a.stiffness ? read_number((*a.stiffness)[s], sw + ".stiffness" + at)
                                 : share * nominal.stiffness;
  spring.damping =
      a.damping ? read_number((*a.damping)[s], sw + ".damping" + at) : share * nominal.damping;
  if (a.cluster) {
    const nlohmann::json& c = (*a.cluster)[s];
    if (!c.is_number_integer() || c.get<long long>() < -1 || c.get<long long>() >= m.clusters)
      throw InputError(sw + ".cluster" + at,
                       "is " + c.dump() +
                           "; expected -1 (none) or a cluster id below \"clusters\" (" +
                           std::to_string(m.clusters) + ")");
    spring.cluster = c.get<int>();
  }
  spring.rest_vector = spring.vector(m.rest_positions);
  return spring;
}

void read_family(const nlohmann::json& fam, const std::string& fw, SpringFamily family,
                 SpringModel& m) {
  FamilyParameters& nominal = m.families[static_cast<int>(family)];
  nominal.stiffness = read_number(field(fam, "stiffness", fw), fw + ".stiffness");
  nominal.damping = read_number(field(fam, "damping", fw), fw + ".damping");
  if (nominal.stiffness < 0)
    throw InputError(fw + ".stiffness", "is negative; expected a stiffness >= 0 N/m");
  if (nominal.damping < 0)
    throw InputError(fw + ".damping", "is negative; expected a damping >= 0 N s/m");
  const nlohmann::json& sp = field(fam, "springs", fw);
  const std::string sw = fw + ".springs";
  SpringArrays a;
  a.points = &field(sp, "points", sw);
  a.weights = &field(sp, "weights", sw);
  a.rest = &field(sp, "rest", sw);
  if (!a.points->is_array() || !a.weights->is_array() || !a.rest->is_array() ||
      a.weights->size() != a.points->size() || a.rest->size() != a.points->size())
    throw InputError(sw, "expected \"points\", \"weights\" and \"rest\" arrays of the same length");
  const size_t count = a.points->size();
  auto optional = [&](const char* key) -> const nlohmann::json* {
    if (!sp.contains(key)) return nullptr;
    if (!sp[key].is_array() || sp[key].size() != count)
      throw InputError(sw + "." + key,
                       "expected one value per spring (" + std::to_string(count) + ")");
    return &sp[key];
  };
  a.offset = optional("offset");
  a.scale = optional("scale");
  a.stiffness = optional("stiffness");
  a.damping = optional("damping");
  a.cluster = optional(sp.contains("cluster") ? "cluster" : "frame");
  for (size_t s = 0; s < count; ++s) m.springs.push_back(read_spring(a, s, sw, family, nominal, m));
}

void read_families(const nlohmann::json& doc, const std::string& name, SpringModel& m) {
  const nlohmann::json& families = field(doc, "families", name);
  if (!families.is_object())
    throw InputError(name + ": families", "expected an object of spring families");
  for (const auto& [fname, fam] : families.items())
    parse_family(fname, name + ": families." + fname);
  // Families in their fixed order (not the document's), so a model read back has its springs
  // in the order it was built with and steps bit for bit the same.
  for (int f = 0; f < kSpringFamilies; ++f) {
    const SpringFamily family = static_cast<SpringFamily>(f);
    std::string fname = family_name(family);
    if (!families.contains(fname) && family == SpringFamily::Tie)
      fname = "spoke";  // the older name
    if (families.contains(fname))
      read_family(families[fname], name + ": families." + fname, family, m);
  }
}

void read_volume(const nlohmann::json& doc, const std::string& name, SpringModel& m) {
  if (!doc.contains("volume")) return;
  const nlohmann::json& vol = doc["volume"];
  if (!vol.is_object() || !vol.contains("modulus") || !vol["modulus"].is_number() ||
      !(vol["modulus"].get<double>() >= 0) || !std::isfinite(vol["modulus"].get<double>()))
    throw InputError(name + ": volume",
                     "is " + vol.dump() + "; expected {\"modulus\": K}, a bulk modulus >= 0 Pa");
  if (m.surface_faces.empty() && vol["modulus"].get<double>() > 0)
    throw InputError(name + ": volume", "needs surface_faces: the volume is the one they enclose");
  set_volume_modulus(m, vol["modulus"].get<double>());
}

}  // namespace

SpringModel model_from_json(const nlohmann::json& doc, const std::string& name) {
  json::require_format(doc, name, "medspring-model", "a medspring model");
  SpringModel m;
  m.damper_mode = parse_damper_mode(
      json::read_string(doc, "damper_mode", name + ":", "along-spring"), name + ": damper_mode");
  read_points(doc, name, m);
  read_faces(doc, name, m);
  read_clusters(doc, name, m);
  read_families(doc, name, m);
  read_volume(doc, name, m);
  if (const std::string bad = validate_model(m); !bad.empty()) throw InputError(name, bad);
  return m;
}

SpringModel read_model(const std::string& path, nlohmann::json* provenance) {
  const nlohmann::json doc = json::read_file(path);
  SpringModel m = model_from_json(doc, path);
  if (provenance) *provenance = doc.value("provenance", nlohmann::json::object());
  return m;
}

void write_model(const std::string& path, const SpringModel& model,
                 const nlohmann::json& provenance, const nlohmann::json& report) {
  write_file_atomic(path, model_to_json(model, provenance, report).dump(1) + "\n");
}

}  // namespace medspring
