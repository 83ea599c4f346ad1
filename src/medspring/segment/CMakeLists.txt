add_library(medspring_segment STATIC
  intensity_model.cpp
  balloon.cpp
  mesh_to_mask.cpp
  segment_volume.cpp
)
target_link_libraries(medspring_segment PUBLIC medspring_image medspring_mesh PRIVATE medspring_options)
