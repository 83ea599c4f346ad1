#include <cstring>
#include <istream>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include "medspring/core/error.hpp"
#include "medspring/mesh/io/mesh_io.hpp"

namespace medspring {

namespace {

enum class Type { I8, U8, I16, U16, I32, U32, F32, F64, Invalid };

Type parse_type(const std::string& s) {
  if (s == "char" || s == "int8") return Type::I8;
  if (s == "uchar" || s == "uint8") return Type::U8;
  if (s == "short" || s == "int16") return Type::I16;
  if (s == "ushort" || s == "uint16") return Type::U16;
  if (s == "int" || s == "int32") return Type::I32;
  if (s == "uint" || s == "uint32") return Type::U32;
  if (s == "float" || s == "float32") return Type::F32;
  if (s == "double" || s == "float64") return Type::F64;
  return Type::Invalid;
}

int type_size(Type t) {
  switch (t) {
    case Type::I8:
    case Type::U8:
      return 1;
    case Type::I16:
    case Type::U16:
      return 2;
    case Type::I32:
    case Type::U32:
    case Type::F32:
      return 4;
    case Type::F64:
      return 8;
    default:
      return 0;
  }
}

struct Property {
  std::string name;
  Type type = Type::Invalid;
  bool is_list = false;
  Type count_type = Type::Invalid;
};

struct Element {
  std::string name;
  long count = 0;
  std::vector<Property> props;
};

// Reads one value of type t from a binary stream, honouring the file's byte order.
class BinaryReader {
 public:
  BinaryReader(std::istream& in, bool big_endian, const std::string& name)
      : m_in(in), m_big(big_endian), m_name(name) {}
  double read(Type t) {
    unsigned char buf[8];
    const int n = type_size(t);
    if (!m_in.read(reinterpret_cast<char*>(buf), n))
      throw InputError(m_name, "ends before all the elements its header declares (truncated?)");
    const bool host_little = [] {
      const std::uint16_t one = 1;
      return *reinterpret_cast<const unsigned char*>(&one) == 1;
    }();
    if (m_big == host_little)
      for (int i = 0; i < n / 2; ++i) std::swap(buf[i], buf[n - 1 - i]);
    switch (t) {
      case Type::I8: {
        std::int8_t v;
        std::memcpy(&v, buf, 1);
        return v;
      }
      case Type::U8:
        return buf[0];
      case Type::I16: {
        std::int16_t v;
        std::memcpy(&v, buf, 2);
        return v;
      }
      case Type::U16: {
        std::uint16_t v;
        std::memcpy(&v, buf, 2);
        return v;
      }
      case Type::I32: {
        std::int32_t v;
        std::memcpy(&v, buf, 4);
        return v;
      }
      case Type::U32: {
        std::uint32_t v;
        std::memcpy(&v, buf, 4);
        return v;
      }
      case Type::F32: {
        float v;
        std::memcpy(&v, buf, 4);
        return v;
      }
      case Type::F64: {
        double v;
        std::memcpy(&v, buf, 8);
        return v;
      }
      default:
        return 0;
    }
  }

 private:
  std::istream& m_in;
  bool m_big;
  const std::string& m_name;
};

constexpr long kMaxElements = 200'000'000;  // refuse absurd headers before allocating

}  // namespace

namespace {

struct Header {
  std::string format;
  std::vector<Element> elements;
};

Property parse_property(std::istringstream& ls, const std::string& line, const std::string& name) {
  Property p;
  std::string t;
  ls >> t;
  if (t == "list") {
    std::string ct, it;
    ls >> ct >> it >> p.name;
    p.is_list = true;
    p.count_type = parse_type(ct);
    p.type = parse_type(it);
    if (p.count_type == Type::Invalid || p.count_type == Type::F32 || p.count_type == Type::F64)
      throw InputError(name, "bad list count type in '" + line + "'");
  } else {
    p.type = parse_type(t);
    ls >> p.name;
  }
  if (p.type == Type::Invalid) throw InputError(name, "unknown property type in '" + line + "'");
  return p;
}

Header read_header(std::istream& in, const std::string& name, MeshReadInfo& info) {
  std::string line;
  if (!std::getline(in, line) || line.rfind("ply", 0) != 0)
    throw InputError(name, "does not start with 'ply'; expected a PLY file");
  Header h;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string tag;
    ls >> tag;
    if (tag == "format") {
      ls >> h.format;
    } else if (tag == "comment" || tag == "obj_info") {
      note_space(line, info);
    } else if (tag == "element") {
      Element e;
      if (!(ls >> e.name >> e.count) || e.count < 0)
        throw InputError(name, "bad header line '" + line + "'; expected 'element <name> <count>'");
      if (e.count > kMaxElements)
        throw InputError(name, "declares " + std::to_string(e.count) + " " + e.name +
                                   " elements; at most " + std::to_string(kMaxElements) +
                                   " are supported");
      h.elements.push_back(e);
    } else if (tag == "property") {
      if (h.elements.empty()) throw InputError(name, "header has a property before any element");
      h.elements.back().props.push_back(parse_property(ls, line, name));
    } else if (tag == "end_header") {
      if (h.format != "ascii" && h.format != "binary_big_endian" &&
          h.format != "binary_little_endian")
        throw InputError(name, "unknown PLY format '" + h.format +
                                   "'; expected ascii, binary_little_endian or binary_big_endian");
      return h;
    }
  }
  throw InputError(name, "header has no end_header line (truncated or not a PLY file)");
}

// Where an element's positions and face indices are among its properties (-1: absent).
struct Layout {
  int x = -1, y = -1, z = -1, faces = -1;
};

Layout layout_of(const Element& e, const std::string& name) {
  Layout l;
  for (size_t k = 0; k < e.props.size(); ++k) {
    const auto& p = e.props[k];
    const int i = static_cast<int>(k);
    if (p.name == "x" && !p.is_list) l.x = i;
    if (p.name == "y" && !p.is_list) l.y = i;
    if (p.name == "z" && !p.is_list) l.z = i;
    if ((p.name == "vertex_indices" || p.name == "vertex_index") && p.is_list) l.faces = i;
  }
  if (e.name == "vertex" && (l.x < 0 || l.y < 0 || l.z < 0))
    throw InputError(name, "vertex element lacks x, y or z");
  if (e.name == "face" && l.faces < 0)
    throw InputError(name, "face element lacks a vertex_indices list");
  return l;
}

// Reads every element's data after the header into `mesh`, ascii or binary.
class BodyReader {
 public:
  BodyReader(std::istream& in, const Header& h, const std::string& name)
      : m_in(in),
        m_ascii(h.format == "ascii"),
        m_bin(in, h.format == "binary_big_endian", name),
        m_name(name) {}

  void read(const Element& e, TriMesh& mesh) {
    const Layout l = layout_of(e, m_name);
    // An element without properties takes no bytes: nothing to read, however many it claims.
    if (e.props.empty()) return;
    const bool is_vertex = e.name == "vertex", is_face = e.name == "face";
    // The count is only a claim until the data is there: reserve a little, let it grow.
    if (is_vertex) mesh.vertices.reserve(std::min<long>(e.count, 1 << 20));
    for (long i = 0; i < e.count; ++i) {
      Vec3 p = Vec3::Zero();
      for (size_t k = 0; k < e.props.size(); ++k) {
        const Property& prop = e.props[k];
        const int ki = static_cast<int>(k);
        if (prop.is_list) {
          read_list(prop, e.name, i);
          if (is_face && ki == l.faces) add_polygon(mesh, i);
        } else {
          const double v = value(prop.type);
          if (ki == l.x) p.x() = v;
          if (ki == l.y) p.y() = v;
          if (ki == l.z) p.z() = v;
        }
      }
      if (is_vertex) mesh.vertices.push_back(p);
    }
  }

 private:
  double value(Type t) {
    if (!m_ascii) return m_bin.read(t);
    double v;
    if (!(m_in >> v))
      throw InputError(m_name, "ends before all the elements its header declares (truncated?)");
    return v;
  }
  void read_list(const Property& prop, const std::string& element, long i) {
    const double cnt = value(prop.count_type);
    if (cnt < 0 || cnt > 1000)
      throw InputError(m_name, "a " + element + " list has " + std::to_string(cnt) + " entries");
    m_poly.clear();
    for (int j = 0; j < static_cast<int>(cnt); ++j) {
      const double idx = value(prop.type);
      if (!(idx >= 0 && idx < 2147483647.0))
        throw InputError(m_name, element + " " + std::to_string(i) + " has an invalid index");
      m_poly.push_back(static_cast<int>(idx));
    }
  }
  void add_polygon(TriMesh& mesh, long i) const {
    if (m_poly.size() < 3)
      throw InputError(m_name, "face " + std::to_string(i) + " has fewer than 3 vertices");
    for (size_t j = 1; j + 1 < m_poly.size(); ++j)
      mesh.faces.push_back({m_poly[0], m_poly[j], m_poly[j + 1]});
  }

  std::istream& m_in;
  bool m_ascii;
  BinaryReader m_bin;
  const std::string& m_name;
  std::vector<int> m_poly;
};

}  // namespace

TriMesh read_ply(std::istream& in, const std::string& name, MeshReadInfo& info) {
  const Header h = read_header(in, name, info);
  TriMesh mesh;
  BodyReader body(in, h, name);
  for (const Element& e : h.elements) body.read(e, mesh);
  return mesh;
}

void write_ply(std::ostream& out, const TriMesh& mesh, const MeshWriteOptions& options) {
  out << "ply\n";
  out << (options.binary ? "format binary_little_endian 1.0\n" : "format ascii 1.0\n");
  out << "comment medspring mesh SPACE=LPS units=mm\n";
  if (!options.comment.empty()) out << "comment " << options.comment << "\n";
  out << "element vertex " << mesh.vertices.size() << "\n";
  out << "property double x\nproperty double y\nproperty double z\n";
  out << "element face " << mesh.faces.size() << "\n";
  out << "property list uchar int vertex_indices\n";
  out << "end_header\n";
  if (options.binary) {
    for (const Vec3& p : mesh.vertices) {
      const double xyz[3] = {p.x(), p.y(), p.z()};
      out.write(reinterpret_cast<const char*>(xyz), sizeof xyz);
    }
    for (const Face& f : mesh.faces) {
      const unsigned char n = 3;
      const std::int32_t idx[3] = {f[0], f[1], f[2]};
      out.write(reinterpret_cast<const char*>(&n), 1);
      out.write(reinterpret_cast<const char*>(idx), sizeof idx);
    }
  } else {
    out.precision(17);  // the header says double: round-trip exactly
    for (const Vec3& p : mesh.vertices) out << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
    for (const Face& f : mesh.faces) out << "3 " << f[0] << ' ' << f[1] << ' ' << f[2] << '\n';
  }
}

}  // namespace medspring
