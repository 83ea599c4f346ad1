add_library(medspring_validate STATIC
  validate.cpp
)
target_link_libraries(medspring_validate PUBLIC medspring_fem medspring_scenario medspring_tune PRIVATE medspring_options)
