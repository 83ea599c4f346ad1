add_library(medspring_model STATIC
  spring_model.cpp
  spring_forces.cpp
  cluster_rotation.cpp
  surface_model.cpp
  model_io.cpp
)
target_link_libraries(medspring_model PUBLIC medspring_mesh PRIVATE medspring_options)
