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

TriMesh read_ply(std::istream& in, const std::string& name, MeshReadInfo& info) {
  std::string line;
  if (!std::getline(in, line) || line.rfind("ply", 0) != 0)
    throw InputError(name, "does not start with 'ply'; expected a PLY file");
  std::string format;
  std::vector<Element> elements;
  bool ended = false;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string tag;
    ls >> tag;
    if (tag == "format") {
      ls >> format;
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
      elements.push_back(e);
    } else if (tag == "property") {
      if (elements.empty()) throw InputError(name, "header has a property before any element");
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
      if (p.type == Type::Invalid)
        throw InputError(name, "unknown property type in '" + line + "'");
      elements.back().props.push_back(p);
    } else if (tag == "end_header") {
      ended = true;
      break;
    }
  }
  if (!ended) throw InputError(name, "header has no end_header line (truncated or not a PLY file)");
  const bool ascii = format == "ascii";
  const bool big = format == "binary_big_endian";
  if (!ascii && !big && format != "binary_little_endian")
    throw InputError(name, "unknown PLY format '" + format +
                               "'; expected ascii, binary_little_endian or binary_big_endian");

  TriMesh mesh;
  BinaryReader bin(in, big, name);
  auto read_value = [&](Type t) -> double {
    if (!ascii) return bin.read(t);
    double v;
    if (!(in >> v))
      throw InputError(name, "ends before all the elements its header declares (truncated?)");
    return v;
  };
  std::vector<int> poly;
  for (const Element& e : elements) {
    const bool is_vertex = e.name == "vertex", is_face = e.name == "face";
    int ix = -1, iy = -1, iz = -1, ifaces = -1;
    for (size_t k = 0; k < e.props.size(); ++k) {
      const auto& p = e.props[k];
      if (p.name == "x" && !p.is_list) ix = static_cast<int>(k);
      if (p.name == "y" && !p.is_list) iy = static_cast<int>(k);
      if (p.name == "z" && !p.is_list) iz = static_cast<int>(k);
      if ((p.name == "vertex_indices" || p.name == "vertex_index") && p.is_list)
        ifaces = static_cast<int>(k);
    }
    if (is_vertex && (ix < 0 || iy < 0 || iz < 0))
      throw InputError(name, "vertex element lacks x, y or z");
    if (is_face && ifaces < 0) throw InputError(name, "face element lacks a vertex_indices list");
    // An element without properties takes no bytes: nothing to read, however many it claims.
    if (e.props.empty()) continue;
    // The count is only a claim until the data is there: reserve a little, let it grow.
    if (is_vertex) mesh.vertices.reserve(std::min<long>(e.count, 1 << 20));
    for (long i = 0; i < e.count; ++i) {
      Vec3 p = Vec3::Zero();
      for (size_t k = 0; k < e.props.size(); ++k) {
        const Property& prop = e.props[k];
        if (prop.is_list) {
          const double cnt = read_value(prop.count_type);
          if (cnt < 0 || cnt > 1000)
            throw InputError(name, "a " + e.name + " list has " + std::to_string(cnt) + " entries");
          poly.clear();
          for (int j = 0; j < static_cast<int>(cnt); ++j) {
            const double idx = read_value(prop.type);
            if (!(idx >= 0 && idx < 2147483647.0))
              throw InputError(name, e.name + " " + std::to_string(i) + " has an invalid index");
            poly.push_back(static_cast<int>(idx));
          }
          if (is_face && static_cast<int>(k) == ifaces) {
            if (poly.size() < 3)
              throw InputError(name, "face " + std::to_string(i) + " has fewer than 3 vertices");
            for (size_t j = 1; j + 1 < poly.size(); ++j)
              mesh.faces.push_back({poly[0], poly[j], poly[j + 1]});
          }
        } else {
          const double v = read_value(prop.type);
          if (static_cast<int>(k) == ix) p.x() = v;
          if (static_cast<int>(k) == iy) p.y() = v;
          if (static_cast<int>(k) == iz) p.z() = v;
        }
      }
      if (is_vertex) mesh.vertices.push_back(p);
    }
  }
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
