#pragma once
// Two meshes as one (b's vertices after a's): disjoint or touching shapes for topology and
// intersection tests.

#include "medspring/mesh/tri_mesh.hpp"

namespace medspring::test {

inline TriMesh merge(const TriMesh& a, const TriMesh& b) {
  TriMesh m = a;
  const int off = a.num_vertices();
  m.vertices.insert(m.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (Face f : b.faces) m.faces.push_back({f[0] + off, f[1] + off, f[2] + off});
  return m;
}

}  // namespace medspring::test
