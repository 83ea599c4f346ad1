add_library(medspring_mesh STATIC
  tri_mesh.cpp
  aabb_tree.cpp
  topology.cpp
  quality.cpp
  self_intersection.cpp
  icosphere.cpp
  halfedge_mesh.cpp
  point_index.cpp
  remesh.cpp
  repair.cpp
  io/mesh_io.cpp
  io/obj.cpp
  io/ply.cpp
  io/stl.cpp
  io/vtp.cpp
)
target_link_libraries(medspring_mesh PUBLIC medspring_core PRIVATE medspring_options)
