// libFuzzer target: read_mesh on PLY bytes.
#define FUZZ_MESH_FORMAT Ply
#include "fuzz_mesh.hpp"
