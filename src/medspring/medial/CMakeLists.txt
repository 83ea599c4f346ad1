add_library(medspring_medial STATIC
  skeleton.cpp
  medial_rep.cpp
  medial_io.cpp
)
target_link_libraries(medspring_medial PUBLIC medspring_image medspring_mesh PRIVATE medspring_options)
