#pragma once
/// @file tri_mesh.hpp
/// @brief The indexed triangle mesh every stage hands to the next, and its basic geometry.

#include <vector>

#include "medspring/core/types.hpp"

namespace medspring {

/// @brief An indexed triangle mesh.
///
/// Positions are in whatever unit the stage works in: millimetres in the patient's LPS frame
/// for imaging and files (as ITK and 3D Slicer use), metres inside the simulation. Faces are
/// counter-clockwise seen from outside, so normals point out of a closed surface.
struct TriMesh {
  std::vector<Vec3> vertices;  ///< #V positions
  std::vector<Face> faces;     ///< #F vertex index triples

  int num_vertices() const { return static_cast<int>(vertices.size()); }
  int num_faces() const { return static_cast<int>(faces.size()); }
};

/// @brief Unnormalised normal of face f: (b - a) x (c - a), length twice the area.
Vec3 face_area_normal(const TriMesh& mesh, int f);
/// @brief Area of face f.
double face_area(const TriMesh& mesh, int f);
/// @brief Unit normal per vertex, the area-weighted mean of its faces' normals. #V.
std::vector<Vec3> vertex_normals(const TriMesh& mesh);
/// @brief Total surface area.
double surface_area(const TriMesh& mesh);
/// @brief Signed enclosed volume by the divergence theorem; positive for an outward closed mesh.
double signed_volume(const TriMesh& mesh);
/// @brief Centroid of the enclosed solid (exact for a closed mesh).
Vec3 volume_centroid(const TriMesh& mesh);
/// @brief Axis-aligned bounds; both zero for an empty mesh.
void bounding_box(const TriMesh& mesh, Vec3& lo, Vec3& hi);
/// @brief Reverses every face's orientation.
void flip_orientation(TriMesh& mesh);
/// @brief Checks indices are in range, faces are not degenerate by index, positions finite.
/// @return an empty string when valid, else the first problem found
std::string validate_indices(const TriMesh& mesh);
/// @brief Applies p -> A p + t to every vertex.
void transform(TriMesh& mesh, const Mat3& A, const Vec3& t);

}  // namespace medspring
