#include "medspring/mesh/tri_mesh.hpp"

#include <string>

namespace medspring {

Vec3 face_area_normal(const TriMesh& mesh, int f) {
  const Face& t = mesh.faces[f];
  const Vec3& a = mesh.vertices[t[0]];
  return (mesh.vertices[t[1]] - a).cross(mesh.vertices[t[2]] - a);
}

double face_area(const TriMesh& mesh, int f) {
  return 0.5 * face_area_normal(mesh, f).norm();
}

std::vector<Vec3> vertex_normals(const TriMesh& mesh) {
  std::vector<Vec3> n(mesh.vertices.size(), Vec3::Zero());
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const Vec3 fn = face_area_normal(mesh, f);
    for (int k = 0; k < 3; ++k) n[mesh.faces[f][k]] += fn;
  }
  for (auto& v : n) {
    const double len = v.norm();
    v = len > 0 ? Vec3(v / len) : Vec3::Zero();
  }
  return n;
}

double surface_area(const TriMesh& mesh) {
  double a = 0;
  for (int f = 0; f < mesh.num_faces(); ++f) a += face_area(mesh, f);
  return a;
}

double signed_volume(const TriMesh& mesh) {
  double v = 0;
  for (const Face& t : mesh.faces)
    v += mesh.vertices[t[0]].dot(mesh.vertices[t[1]].cross(mesh.vertices[t[2]]));
  return v / 6.0;
}

Vec3 volume_centroid(const TriMesh& mesh) {
  // Sum of tetrahedra (origin, a, b, c); shifting to a vertex first keeps the sum well conditioned.
  if (mesh.vertices.empty()) return Vec3::Zero();
  const Vec3 o = mesh.vertices[0];
  double vol = 0;
  Vec3 c = Vec3::Zero();
  for (const Face& t : mesh.faces) {
    const Vec3 a = mesh.vertices[t[0]] - o, b = mesh.vertices[t[1]] - o,
               d = mesh.vertices[t[2]] - o;
    const double v = a.dot(b.cross(d)) / 6.0;
    vol += v;
    c += v * (a + b + d) / 4.0;
  }
  return vol != 0 ? Vec3(o + c / vol) : o;
}

void bounding_box(const TriMesh& mesh, Vec3& lo, Vec3& hi) {
  if (mesh.vertices.empty()) {
    lo = hi = Vec3::Zero();
    return;
  }
  lo = hi = mesh.vertices[0];
  for (const Vec3& p : mesh.vertices) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
}

void flip_orientation(TriMesh& mesh) {
  for (Face& t : mesh.faces) std::swap(t[1], t[2]);
}

std::string validate_indices(const TriMesh& mesh) {
  const int n = mesh.num_vertices();
  for (int v = 0; v < n; ++v)
    if (!mesh.vertices[v].allFinite())
      return "vertex " + std::to_string(v) + " has a non-finite coordinate";
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const Face& t = mesh.faces[f];
    for (int k = 0; k < 3; ++k)
      if (t[k] < 0 || t[k] >= n)
        return "face " + std::to_string(f) + " refers to vertex " + std::to_string(t[k]) + " of " +
               std::to_string(n);
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2])
      return "face " + std::to_string(f) + " repeats a vertex";
  }
  return {};
}

void transform(TriMesh& mesh, const Mat3& A, const Vec3& t) {
  for (Vec3& p : mesh.vertices) p = A * p + t;
  if (A.determinant() < 0) flip_orientation(mesh);
}

}  // namespace medspring
