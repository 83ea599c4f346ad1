cmake_minimum_required(VERSION 3.24)  # the WHOLE_ARCHIVE link feature (Debian 12 has 3.25)
# C as well as C++: ITK's config runs a C test compile for HDF5.
project(medspring VERSION 0.1.0 DESCRIPTION "Real-time soft-tissue simulation: hybrid mass-spring + medial model" LANGUAGES C CXX)

option(MEDSPRING_BUILD_TESTS "Build the GoogleTest suite" ON)
option(MEDSPRING_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(MEDSPRING_BUILD_RENDER "Offscreen figures (EGL, OpenGL): `medspring render` and the pipeline's figures" ON)
option(MEDSPRING_BUILD_VIEWER "The interactive viewer (GLFW, Dear ImGui; needs MEDSPRING_BUILD_RENDER)" ON)
option(MEDSPRING_WITH_BULLET "Bullet's soft body as the benchmark's peer (without it `bench` times medspring alone)" ON)
option(MEDSPRING_BUILD_PYTHON "The Python module (pybind11, Debian's python3)" ON)
option(MEDSPRING_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MEDSPRING_WERROR "Treat warnings as errors" OFF)
option(MEDSPRING_TSAN "Build with ThreadSanitizer (clang; the tsan preset builds the real-time loop's tests)" OFF)
option(MEDSPRING_FUZZ "Build the libFuzzer targets of the file readers (clang only; see scripts/fuzz.sh)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
# One position-independent tree serves the CLI, the shared library, the C library and the
# Python module: the stage libraries are static, and the shared ones take them whole.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

find_program(MEDSPRING_CCACHE ccache)
if(MEDSPRING_CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${MEDSPRING_CCACHE})
  set(CMAKE_C_COMPILER_LAUNCHER ${MEDSPRING_CCACHE})
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)

# Every target gets the same warnings; sanitizers when asked.
add_library(medspring_options INTERFACE)
target_compile_options(medspring_options INTERFACE -Wall -Wextra -Wno-unused-parameter)
if(MEDSPRING_WERROR)
  target_compile_options(medspring_options INTERFACE -Werror)
endif()
if(MEDSPRING_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MEDSPRING_FUZZ needs clang (libFuzzer); configure with CXX=clang++-14 CC=clang-14 or the sanitize preset")
  endif()
  # The fuzz tree is also the sanitizer tree (the sanitize preset): one clang build of the
  # libraries with ASan and UBSan serves the tests and the fuzz targets.
  set(MEDSPRING_SANITIZE ON)
endif()
if(MEDSPRING_SANITIZE)
  target_compile_options(medspring_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(medspring_options INTERFACE -fsanitize=address,undefined)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    # No UBSan in the system headers' code (cmake/ubsan_ignorelist.txt says why). clang 14 does
    # not define GCC's __SANITIZE_ADDRESS__, which the tests and Eigen read.
    target_compile_options(medspring_options INTERFACE -fsanitize-ignorelist=${PROJECT_SOURCE_DIR}/cmake/ubsan_ignorelist.txt
                                                       -D__SANITIZE_ADDRESS__)
  endif()
endif()
if(MEDSPRING_TSAN)
  target_compile_options(medspring_options INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(medspring_options INTERFACE -fsanitize=thread)
endif()
if(MEDSPRING_FUZZ)
  # Coverage feedback for libFuzzer in every library the readers use; the fuzz targets add
  # libFuzzer's main at link time (fuzz/CMakeLists.txt), other programs link without it (the
  # sanitizer runtime has empty hooks for the coverage calls).
  target_compile_options(medspring_options INTERFACE -fsanitize=fuzzer-no-link)
endif()

if(MEDSPRING_BUILD_VIEWER AND NOT MEDSPRING_BUILD_RENDER)
  message(FATAL_ERROR "MEDSPRING_BUILD_VIEWER needs MEDSPRING_BUILD_RENDER (the viewer draws with the renderer's scene)")
endif()

if(MEDSPRING_BUILD_TESTS)
  enable_testing()  # before any folder adds its tests (python/ does)
endif()

add_subdirectory(src)
add_subdirectory(bench/suite)  # used by `medspring bench`, so built even without MEDSPRING_BUILD_BENCH
add_subdirectory(apps)
if(MEDSPRING_BUILD_PYTHON)
  add_subdirectory(python)
endif()
include(cmake/install.cmake)

if(MEDSPRING_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(MEDSPRING_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(MEDSPRING_FUZZ)
  add_subdirectory(fuzz)
endif()
