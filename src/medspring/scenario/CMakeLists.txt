add_library(medspring_scenario STATIC
  scenario.cpp
  run.cpp
  soak.cpp
)
target_link_libraries(medspring_scenario PUBLIC medspring_interact PRIVATE medspring_options)
