#include "medspring/mesh/io/mesh_io.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "medspring/core/error.hpp"
#include "medspring/core/staged_output.hpp"

namespace fs = std::filesystem;

namespace medspring {

MeshFormat mesh_format_from_path(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (ext == ".obj") return MeshFormat::Obj;
  if (ext == ".ply") return MeshFormat::Ply;
  if (ext == ".stl") return MeshFormat::Stl;
  if (ext == ".vtp") return MeshFormat::Vtp;
  throw InputError(path.string(),
                   "unknown mesh format '" + ext + "'; expected .obj, .ply, .stl or .vtp");
}

void note_space(const std::string& comment, MeshReadInfo& info) {
  std::string up = comment;
  std::transform(up.begin(), up.end(), up.begin(), [](unsigned char c) { return std::toupper(c); });
  if (up.find("SPACE=RAS") != std::string::npos)
    info.space = "RAS";
  else if (up.find("SPACE=LPS") != std::string::npos)
    info.space = "LPS";
}

TriMesh read_mesh(std::istream& in, MeshFormat format, const std::string& name,
                  MeshReadInfo* info) {
  MeshReadInfo local;
  MeshReadInfo& inf = info ? *info : local;
  TriMesh mesh;
  switch (format) {
    case MeshFormat::Obj:
      mesh = read_obj(in, name, inf);
      break;
    case MeshFormat::Ply:
      mesh = read_ply(in, name, inf);
      break;
    case MeshFormat::Stl:
      mesh = read_stl(in, name, inf);
      break;
    case MeshFormat::Vtp:
      mesh = read_vtp(in, name, inf);
      break;
  }
  if (const std::string bad = validate_indices(mesh); !bad.empty()) throw InputError(name, bad);
  if (mesh.faces.empty())
    throw InputError(name, "has no triangles; expected a triangle surface mesh");
  if (inf.space == "RAS") {
    // RAS -> LPS negates x and y: a rotation, so the orientation is kept.
    for (Vec3& p : mesh.vertices) p = Vec3(-p.x(), -p.y(), p.z());
    inf.converted_from_ras = true;
    inf.space = "LPS";
  }
  return mesh;
}

TriMesh read_mesh(const fs::path& path, MeshReadInfo* info) {
  const MeshFormat format = mesh_format_from_path(path);
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path.string(), "no such file");
  if (fs::is_directory(path, ec))
    throw InputError(path.string(), "is a folder; expected a mesh file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "cannot open for reading");
  return read_mesh(in, format, path.string(), info);
}

void write_mesh(std::ostream& out, MeshFormat format, const TriMesh& mesh,
                const MeshWriteOptions& options) {
  switch (format) {
    case MeshFormat::Obj:
      write_obj(out, mesh, options);
      break;
    case MeshFormat::Ply:
      write_ply(out, mesh, options);
      break;
    case MeshFormat::Stl:
      write_stl(out, mesh, options);
      break;
    case MeshFormat::Vtp:
      write_vtp(out, mesh, options);
      break;
  }
}

void write_mesh(const fs::path& path, const TriMesh& mesh, const MeshWriteOptions& options) {
  const MeshFormat format = mesh_format_from_path(path);
  std::ostringstream buffer(std::ios::binary);
  write_mesh(buffer, format, mesh, options);
  write_file_atomic(path, buffer.str());
}

}  // namespace medspring
