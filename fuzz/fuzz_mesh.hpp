#pragma once
/// @file fuzz_mesh.hpp
/// @brief The body of the four mesh targets (fuzz_mesh_obj.cpp, ...): one reader each, so each
/// target's corpus stays in its own format. Each defines FUZZ_MESH_FORMAT before including this,
/// and FUZZ_MESH_LOSSY where the writer rounds (STL's floats can weld a thin triangle away).

#include <sstream>

#include "fuzz_support.hpp"
#include "medspring/mesh/io/mesh_io.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  medspring::set_log_level("off");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace medspring;
  std::istringstream in(fuzz::as_string(data, size), std::ios::binary);
  TriMesh mesh;
  try {
    mesh = read_mesh(in, MeshFormat::FUZZ_MESH_FORMAT, "fuzz-input", nullptr);
  } catch (const InputError&) {
    return 0;
  }
  // What read_mesh accepts, it promises is a valid triangle mesh; the writer must take it and
  // the reader read it back.
  fuzz::check(validate_indices(mesh).empty() && !mesh.faces.empty(),
              "read_mesh returned an invalid mesh");
  std::stringstream out(std::ios::in | std::ios::out | std::ios::binary);
  write_mesh(out, MeshFormat::FUZZ_MESH_FORMAT, mesh);
  try {
    const TriMesh again = read_mesh(out, MeshFormat::FUZZ_MESH_FORMAT, "fuzz-roundtrip", nullptr);
    fuzz::check(again.num_faces() <= mesh.num_faces(),
                "the written mesh read back with more faces");
  } catch (const InputError& e) {
#ifndef FUZZ_MESH_LOSSY
    std::fprintf(stderr, "%s\n", e.what());
    fuzz::check(false, "a mesh read from this input, once written, is refused on reading back");
#endif
  }
  return 0;
}
