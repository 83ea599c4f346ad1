add_library(medspring_hybrid STATIC
  hybrid_model.cpp
)
target_link_libraries(medspring_hybrid PUBLIC medspring_model medspring_medial PRIVATE medspring_options)
