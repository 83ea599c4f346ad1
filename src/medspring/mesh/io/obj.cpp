#include <istream>
#include <ostream>
#include <sstream>
#include <string>

#include "medspring/core/error.hpp"
#include "medspring/mesh/io/mesh_io.hpp"

namespace medspring {

TriMesh read_obj(std::istream& in, const std::string& name, MeshReadInfo& info) {
  TriMesh mesh;
  std::string line;
  long line_no = 0;
  std::vector<int> poly;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    if (line[0] == '#') {
      note_space(line, info);
      continue;
    }
    std::istringstream ls(line);
    std::string tag;
    ls >> tag;
    if (tag == "v") {
      double x, y, z;
      if (!(ls >> x >> y >> z))
        throw InputError(name, "line " + std::to_string(line_no) + ": expected 'v x y z'");
      mesh.vertices.emplace_back(x, y, z);
    } else if (tag == "f") {
      poly.clear();
      std::string token;
      while (ls >> token) {
        // "7", "7/1", "7//3", "7/1/3"; negative indices count back from the last vertex.
        long idx = 0;
        try {
          size_t used = 0;
          idx = std::stol(token, &used);
        } catch (...) {
          throw InputError(name,
                           "line " + std::to_string(line_no) + ": bad face index '" + token + "'");
        }
        if (idx == 0)
          throw InputError(
              name, "line " + std::to_string(line_no) + ": face index 0 (OBJ counts from 1)");
        const long n = static_cast<long>(mesh.vertices.size());
        const long v = idx > 0 ? idx - 1 : n + idx;
        if (v < 0 || v >= n)
          throw InputError(name, "line " + std::to_string(line_no) + ": face refers to vertex " +
                                     token + " but only " + std::to_string(n) +
                                     " are defined before it");
        poly.push_back(static_cast<int>(v));
      }
      if (poly.size() < 3)
        throw InputError(name,
                         "line " + std::to_string(line_no) + ": a face needs at least 3 vertices");
      for (size_t k = 1; k + 1 < poly.size(); ++k)
        mesh.faces.push_back({poly[0], poly[k], poly[k + 1]});
    }
    // vt, vn, g, o, s, usemtl, mtllib: not geometry we use.
  }
  if (in.bad()) throw InputError(name, "read error");
  return mesh;
}

void write_obj(std::ostream& out, const TriMesh& mesh, const MeshWriteOptions& options) {
  out << "# medspring mesh SPACE=LPS units=mm\n";
  if (!options.comment.empty()) out << "# " << options.comment << "\n";
  out.precision(9);
  for (const Vec3& p : mesh.vertices) out << "v " << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
  for (const Face& f : mesh.faces)
    out << "f " << f[0] + 1 << ' ' << f[1] + 1 << ' ' << f[2] + 1 << '\n';
}

}  // namespace medspring
