#include <cstring>
#include <istream>
#include <iterator>
#include <map>
#include <ostream>
#include <sstream>
#include <string>

#include "medspring/core/error.hpp"
#include "medspring/mesh/io/mesh_io.hpp"

namespace medspring {

namespace {

// STL repeats each vertex per triangle; identical coordinates are merged back into one vertex.
class VertexWelder {
 public:
  explicit VertexWelder(TriMesh& mesh) : m_mesh(mesh) {}
  int add(const Vec3& p) {
    const auto key = std::array<double, 3>{p.x(), p.y(), p.z()};
    auto [it, inserted] = m_index.emplace(key, m_mesh.num_vertices());
    if (inserted) m_mesh.vertices.push_back(p);
    return it->second;
  }

 private:
  TriMesh& m_mesh;
  std::map<std::array<double, 3>, int> m_index;
};

void add_triangle(TriMesh& mesh, VertexWelder& weld, const Vec3 (&p)[3]) {
  const Face f = {weld.add(p[0]), weld.add(p[1]), weld.add(p[2])};
  // A triangle whose corners weld together has no area; STL writers emit them, we skip them.
  if (f[0] != f[1] && f[1] != f[2] && f[0] != f[2]) mesh.faces.push_back(f);
}

}  // namespace

TriMesh read_stl(std::istream& in, const std::string& name, MeshReadInfo& info) {
  const std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  TriMesh mesh;
  VertexWelder weld(mesh);
  // Binary when the size matches the triangle count; some binary files also begin with "solid".
  if (data.size() >= 84) {
    std::uint32_t n = 0;
    std::memcpy(&n, data.data() + 80, 4);
    if (data.size() == 84 + 50ull * n) {
      note_space(data.substr(0, 80), info);
      for (std::uint32_t t = 0; t < n; ++t) {
        const char* rec = data.data() + 84 + 50ull * t;
        Vec3 p[3];
        for (int k = 0; k < 3; ++k) {
          float xyz[3];
          std::memcpy(xyz, rec + 12 + 12 * k, 12);
          p[k] = Vec3(xyz[0], xyz[1], xyz[2]);
        }
        add_triangle(mesh, weld, p);
      }
      return mesh;
    }
  }
  if (data.rfind("solid", 0) != 0)
    throw InputError(name,
                     "is neither binary STL (size does not match its triangle count) nor ascii STL "
                     "(no 'solid')");
  std::istringstream ls(data);
  std::string line;
  std::getline(ls, line);
  note_space(line, info);
  std::string word;
  Vec3 p[3];
  int k = 0;
  while (ls >> word) {
    if (word == "vertex") {
      double x, y, z;
      if (!(ls >> x >> y >> z)) throw InputError(name, "bad 'vertex' line; expected three numbers");
      if (k >= 3) throw InputError(name, "a facet has more than three vertices");
      p[k++] = Vec3(x, y, z);
    } else if (word == "endloop") {
      if (k != 3)
        throw InputError(name, "a facet has " + std::to_string(k) + " vertices; expected 3");
      add_triangle(mesh, weld, p);
      k = 0;
    }
  }
  return mesh;
}

void write_stl(std::ostream& out, const TriMesh& mesh, const MeshWriteOptions& options) {
  if (!options.binary) {
    out << "solid medspring SPACE=LPS units=mm\n";
    out.precision(9);
    for (int f = 0; f < mesh.num_faces(); ++f) {
      const Vec3 n = face_area_normal(mesh, f).normalized();
      out << " facet normal " << n.x() << ' ' << n.y() << ' ' << n.z() << "\n  outer loop\n";
      for (int v : mesh.faces[f]) {
        const Vec3& p = mesh.vertices[v];
        out << "   vertex " << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
      }
      out << "  endloop\n endfacet\n";
    }
    out << "endsolid medspring\n";
    return;
  }
  char header[80] = {};
  const std::string text = "medspring mesh SPACE=LPS units=mm";
  std::memcpy(header, text.data(), text.size());
  out.write(header, 80);
  const std::uint32_t n = static_cast<std::uint32_t>(mesh.faces.size());
  out.write(reinterpret_cast<const char*>(&n), 4);
  for (int f = 0; f < mesh.num_faces(); ++f) {
    float rec[12];
    const Vec3 nrm = face_area_normal(mesh, f).normalized();
    for (int c = 0; c < 3; ++c) rec[c] = static_cast<float>(nrm[c]);
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c)
        rec[3 + 3 * k + c] = static_cast<float>(mesh.vertices[mesh.faces[f][k]][c]);
    out.write(reinterpret_cast<const char*>(rec), sizeof rec);
    const std::uint16_t attr = 0;
    out.write(reinterpret_cast<const char*>(&attr), 2);
  }
}

}  // namespace medspring
