add_library(medspring_tune STATIC
  tune.cpp
)
target_link_libraries(medspring_tune PUBLIC medspring_interact PRIVATE medspring_options)
