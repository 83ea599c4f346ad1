find_package(benchmark REQUIRED)

add_executable(bench_segment bench_segment.cpp)
target_link_libraries(bench_segment PRIVATE medspring_segment benchmark::benchmark medspring_options)
target_compile_definitions(bench_segment PRIVATE MEDSPRING_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")

add_executable(bench_solve bench_solve.cpp)
target_link_libraries(bench_solve PRIVATE medspring_benchsuite benchmark::benchmark medspring_options)

add_executable(bench_medial bench_medial.cpp)
target_link_libraries(bench_medial PRIVATE medspring_medial medspring_segment benchmark::benchmark medspring_options)
target_compile_definitions(bench_medial PRIVATE MEDSPRING_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")

add_executable(bench_fem bench_fem.cpp)
target_include_directories(bench_fem PRIVATE ${MEDSPRING_SUITESPARSE_INCLUDE})
target_link_libraries(bench_fem PRIVATE medspring_fem benchmark::benchmark medspring_options ${MEDSPRING_CHOLMOD})

add_executable(bench_tissue bench_tissue.cpp)
target_link_libraries(bench_tissue PRIVATE medspring_api benchmark::benchmark medspring_options)
