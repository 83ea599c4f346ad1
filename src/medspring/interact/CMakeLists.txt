add_library(medspring_interact STATIC
  interaction.cpp
  simulation.cpp
  coupling.cpp
)
target_link_libraries(medspring_interact PUBLIC medspring_solve PRIVATE medspring_options)
