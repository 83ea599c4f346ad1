add_library(medspring_solve STATIC
  solver.cpp
  symplectic_euler.cpp
  implicit_euler.cpp
  projective_dynamics.cpp
)
target_link_libraries(medspring_solve PUBLIC medspring_model PRIVATE medspring_options)
