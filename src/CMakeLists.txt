# One library per pipeline stage; dependencies run one way:
# core <- mesh <- image <- segment
#              <- image <- medial <- hybrid
#      <- mesh <- model <- solve <- interact <- scenario <- render <- viewer
#                                      interact <- tune
#                                      scenario <- realtime
#                 model <- hybrid
#                 model <- fem
#    fem, scenario, tune <- validate
#              image <- render
#   segment, medial, hybrid, tune, render <- pipeline (the jobs on files)
#                       pipeline, realtime <- api (Tissue, and the C API over it)
# The stages are static libraries (the tests link the ones they test); `medspring`, the shared
# library users link, holds all of them but the viewer.
configure_file(medspring/core/version.hpp.in ${PROJECT_BINARY_DIR}/include/medspring/core/version.hpp @ONLY)

add_subdirectory(medspring/core)
add_subdirectory(medspring/mesh)
add_subdirectory(medspring/image)
add_subdirectory(medspring/segment)
add_subdirectory(medspring/model)
add_subdirectory(medspring/solve)
add_subdirectory(medspring/interact)
add_subdirectory(medspring/medial)
add_subdirectory(medspring/hybrid)
add_subdirectory(medspring/scenario)
add_subdirectory(medspring/tune)
add_subdirectory(medspring/fem)
add_subdirectory(medspring/validate)
add_subdirectory(medspring/realtime)
add_subdirectory(medspring/pipeline)
add_subdirectory(medspring/api)
if(MEDSPRING_BUILD_RENDER)
  add_subdirectory(medspring/render)
endif()
if(MEDSPRING_BUILD_VIEWER)
  add_subdirectory(medspring/viewer)
endif()

set(MEDSPRING_STAGES medspring_core medspring_mesh medspring_image medspring_segment medspring_model medspring_solve
    medspring_interact medspring_medial medspring_hybrid medspring_scenario medspring_tune medspring_fem medspring_validate
    medspring_realtime)
if(MEDSPRING_BUILD_RENDER)
  list(APPEND MEDSPRING_STAGES medspring_render)
endif()
list(APPEND MEDSPRING_STAGES medspring_pipeline medspring_api)
set(MEDSPRING_STAGES ${MEDSPRING_STAGES} PARENT_SCOPE)

# The shared library: every stage whole, exporting only medspring's own symbols (the version
# script): ITK, CHOLMOD, METIS and OpenGL stay private, so a user's build never sees them.
add_library(medspring SHARED medspring/core/version.cpp)
add_library(medspring::medspring ALIAS medspring)
# CMake's WHOLE_ARCHIVE feature refuses a library that also comes in transitively, so the
# archives are named by file between the linker's flags, then once more as targets for what
# they link (ITK, CHOLMOD, OpenMP, ...).
set(whole "")
foreach(stage ${MEDSPRING_STAGES})
  list(APPEND whole $<TARGET_FILE:${stage}>)
endforeach()
add_dependencies(medspring ${MEDSPRING_STAGES})
target_link_libraries(medspring PRIVATE -Wl,--whole-archive ${whole} -Wl,--no-whole-archive ${MEDSPRING_STAGES} medspring_options
                      PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json spdlog::spdlog)
target_include_directories(medspring PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
                                            $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include> $<INSTALL_INTERFACE:include>)
target_compile_features(medspring PUBLIC cxx_std_20)
target_link_options(medspring PRIVATE -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/medspring.map)
set_target_properties(medspring PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
                      LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/medspring.map EXPORT_NAME medspring)

# The C API (medspring.h): its own shared library over the C++ one, exporting only the C calls.
add_library(medspring_c SHARED medspring/api/c_api.cpp)
add_library(medspring::medspring_c ALIAS medspring_c)
target_link_libraries(medspring_c PRIVATE medspring medspring_options)
target_link_options(medspring_c PRIVATE -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/medspring_c.map)
# Every symbol resolved at link time (a sanitizer's runtime comes with the program instead).
if(NOT MEDSPRING_SANITIZE AND NOT MEDSPRING_TSAN)
  target_link_options(medspring PRIVATE -Wl,--no-undefined)
  target_link_options(medspring_c PRIVATE -Wl,--no-undefined)
endif()
set_target_properties(medspring_c PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
                      LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/medspring_c.map EXPORT_NAME medspring_c)
target_include_directories(medspring_c PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src> $<INSTALL_INTERFACE:include>)
