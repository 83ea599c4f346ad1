// libFuzzer target: read_mesh on STL bytes.
#define FUZZ_MESH_FORMAT Stl
#define FUZZ_MESH_LOSSY
#include "fuzz_mesh.hpp"
