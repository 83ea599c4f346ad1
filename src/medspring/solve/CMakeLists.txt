add_library(medspring_solve STATIC
  solver.cpp
  symplectic_euler.cpp
  implicit_euler.cpp
  projective_dynamics.cpp
  spring_kernels.cpp
  cholesky3.cpp
  low_rank_correction.cpp
  thread_trial.cpp
)
find_package(OpenMP REQUIRED)
find_library(MEDSPRING_METIS metis REQUIRED)
target_link_libraries(medspring_solve PUBLIC medspring_model PRIVATE medspring_options OpenMP::OpenMP_CXX ${MEDSPRING_METIS})
# Nothing here reads errno or traps on floating-point exceptions; without them the square roots
# and selects of the local step vectorise instead of branching and calling libm. Lane4 values
# (solve/simd.hpp) never cross a call, so the ABI note on AVX vector returns does not apply.
target_compile_options(medspring_solve PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-math-errno -fno-trapping-math -Wno-psabi>)
