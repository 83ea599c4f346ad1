// libFuzzer target: read_mesh on VTP bytes.
#define FUZZ_MESH_FORMAT Vtp
#include "fuzz_mesh.hpp"
