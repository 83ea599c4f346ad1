# The finite-element reference: tetrahedral meshes (TetGen, run as a program), hyperelastic
# materials on linear and quadratic tets, and a static Newton solver shared with the spring models.
add_library(medspring_fem STATIC
  tet_mesh.cpp
  quadratic_mesh.cpp
  elasticity.cpp
  fem_model.cpp
  statics.cpp
  self_contact.cpp
)
find_library(MEDSPRING_CHOLMOD cholmod REQUIRED)
find_path(MEDSPRING_SUITESPARSE_INCLUDE cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
target_include_directories(medspring_fem PRIVATE ${MEDSPRING_SUITESPARSE_INCLUDE})
find_package(OpenMP REQUIRED)
target_link_libraries(medspring_fem PUBLIC medspring_model PRIVATE medspring_options OpenMP::OpenMP_CXX ${MEDSPRING_CHOLMOD})
