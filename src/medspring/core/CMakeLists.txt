add_library(medspring_core STATIC
  error.cpp
  log.cpp
  plot.cpp
  png.cpp
  json_read.cpp
  exact_json.cpp
  progress.cpp
  staged_output.cpp
)
target_include_directories(medspring_core PUBLIC ${PROJECT_SOURCE_DIR}/src ${PROJECT_BINARY_DIR}/include)
find_package(PNG REQUIRED)
# Plots: PLplot, drawn by its cairo driver into memory (plplot-driver-cairo).
find_package(PkgConfig REQUIRED)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)
target_link_libraries(medspring_core PUBLIC Eigen3::Eigen spdlog::spdlog nlohmann_json::nlohmann_json PRIVATE medspring_options PNG::PNG PkgConfig::PLPLOT)
