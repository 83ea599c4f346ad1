// libFuzzer target: read_mesh on OBJ bytes.
#define FUZZ_MESH_FORMAT Obj
#include "fuzz_mesh.hpp"
