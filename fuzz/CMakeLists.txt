# libFuzzer targets, one per file reader (scripts/fuzz.sh builds and runs them). Each links only
# the library its reader lives in, so the clang build stays small.
# Debian's ITK 5.2 headers know only GCC ("#error Unsupported compiler" under clang). The one file
# that includes ITK (src/medspring/image/itk_bridge.cpp) gets a copy of the detection header that takes
# clang for the GCC it emulates, force-included so ITK's own is skipped by its include guard.
find_package(ITK REQUIRED COMPONENTS ITKCommon)
find_file(MEDSPRING_ITK_DETECTION itk_compiler_detection.h PATHS ${ITK_INCLUDE_DIRS} NO_DEFAULT_PATH REQUIRED)
get_filename_component(itk_include ${MEDSPRING_ITK_DETECTION} DIRECTORY)
set(shim ${CMAKE_CURRENT_BINARY_DIR}/itk_shim)
file(READ ${MEDSPRING_ITK_DETECTION} detection)
string(REPLACE "#  if ITK_COMPILER_IS_GNU\n" "#  if ITK_COMPILER_IS_GNU || ITK_COMPILER_IS_Clang\n" detection "${detection}")
file(WRITE ${shim}/itk_compiler_detection.h "${detection}")
file(READ ${itk_include}/compilers/ITK_COMPILER_INFO_GNU_CXX.h gnu)
# clang says it is GCC 4.2; it has every C++11 feature the GCC 12 branch assumes.
string(REPLACE "(__GNUC__ * 100 + __GNUC_MINOR__)" "(1200)" gnu "${gnu}")
file(WRITE ${shim}/compilers/ITK_COMPILER_INFO_GNU_CXX.h "${gnu}")
set_property(SOURCE ${PROJECT_SOURCE_DIR}/src/medspring/image/itk_bridge.cpp DIRECTORY ${PROJECT_SOURCE_DIR}/src/medspring/image
             APPEND PROPERTY COMPILE_OPTIONS -include ${shim}/itk_compiler_detection.h)

function(medspring_fuzz name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS;DEFINES" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  target_link_libraries(${name} PRIVATE ${F_LIBS} medspring_options)
  target_compile_definitions(${name} PRIVATE ${F_DEFINES})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

medspring_fuzz(fuzz_volume SOURCES fuzz_volume.cpp LIBS medspring_image ZLIB::ZLIB)
medspring_fuzz(fuzz_mesh_obj SOURCES fuzz_mesh_obj.cpp LIBS medspring_mesh)
medspring_fuzz(fuzz_mesh_ply SOURCES fuzz_mesh_ply.cpp LIBS medspring_mesh)
medspring_fuzz(fuzz_mesh_stl SOURCES fuzz_mesh_stl.cpp LIBS medspring_mesh)
medspring_fuzz(fuzz_mesh_vtp SOURCES fuzz_mesh_vtp.cpp LIBS medspring_mesh)
medspring_fuzz(fuzz_model SOURCES fuzz_model.cpp LIBS medspring_model)
medspring_fuzz(fuzz_scenario SOURCES fuzz_scenario.cpp LIBS medspring_scenario)
medspring_fuzz(fuzz_medial SOURCES fuzz_medial.cpp LIBS medspring_medial)

# Writes the seed corpora (fuzz/corpus/<target>/) with the project's own writers.
add_executable(fuzz_make_seeds make_seeds.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE medspring_image medspring_model medspring_medial medspring_scenario medspring_options ZLIB::ZLIB)
