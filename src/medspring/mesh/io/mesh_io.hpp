#pragma once
/// @file mesh_io.hpp
/// @brief Reading and writing triangle meshes: OBJ, PLY (ascii and binary), STL, VTK XML PolyData.
///
/// Files hold millimetres in the patient's LPS frame, the frame ITK uses and 3D Slicer writes
/// its models in; the writers say so in the header where the format has one ("SPACE=LPS").
/// A file whose header declares SPACE=RAS (Slicer's older models) is converted to LPS on read.

#include <filesystem>
#include <iosfwd>
#include <string>

#include "medspring/mesh/tri_mesh.hpp"

namespace medspring {

/// @brief The mesh file formats medspring reads and writes.
enum class MeshFormat { Obj, Ply, Stl, Vtp };

/// @brief Settings of write_mesh().
struct MeshWriteOptions {
  bool binary = true;  ///< PLY and STL: binary (little endian) rather than ascii
  /// Free text for the header (provenance); one line. The frame is always added.
  std::string comment;
};

/// @brief What the reader learned beyond the mesh.
struct MeshReadInfo {
  std::string space = "LPS";  ///< frame declared in the file ("LPS" when none was declared)
  bool converted_from_ras = false;
};

/// @brief The format for a path, from its extension (.obj, .ply, .stl, .vtp).
/// @throws InputError for any other extension
MeshFormat mesh_format_from_path(const std::filesystem::path& path);

/// @brief Reads a triangle mesh; polygons are split into triangles, STL's repeated vertices merged.
/// @throws InputError naming the file for a missing, unreadable, truncated or malformed file
TriMesh read_mesh(const std::filesystem::path& path, MeshReadInfo* info = nullptr);

/// @brief Writes a mesh through a temporary file and a rename (never a half-written file).
/// @throws InputError naming the file when it cannot be written
void write_mesh(const std::filesystem::path& path, const TriMesh& mesh,
                const MeshWriteOptions& options = {});

/// @brief Writes into a stream in the given format (used by write_mesh and tests).
void write_mesh(std::ostream& out, MeshFormat format, const TriMesh& mesh,
                const MeshWriteOptions& options = {});

/// @brief Reads from a stream in the given format; `name` is used in error messages.
TriMesh read_mesh(std::istream& in, MeshFormat format, const std::string& name,
                  MeshReadInfo* info = nullptr);

// Per-format entry points (implemented one format per file).
TriMesh read_obj(std::istream& in, const std::string& name, MeshReadInfo& info);
void write_obj(std::ostream& out, const TriMesh& mesh, const MeshWriteOptions& options);
TriMesh read_ply(std::istream& in, const std::string& name, MeshReadInfo& info);
void write_ply(std::ostream& out, const TriMesh& mesh, const MeshWriteOptions& options);
TriMesh read_stl(std::istream& in, const std::string& name, MeshReadInfo& info);
void write_stl(std::ostream& out, const TriMesh& mesh, const MeshWriteOptions& options);
TriMesh read_vtp(std::istream& in, const std::string& name, MeshReadInfo& info);
void write_vtp(std::ostream& out, const TriMesh& mesh, const MeshWriteOptions& options);

/// @brief Looks for "SPACE=RAS" or "SPACE=LPS" in a header comment and records it in `info`.
void note_space(const std::string& comment, MeshReadInfo& info);

}  // namespace medspring
