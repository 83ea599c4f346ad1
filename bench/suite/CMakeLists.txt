# The benchmark suite shared by `medspring bench` and bench/bench_solve. Bullet (the peer
# engine) is private to bullet_peer.cpp; without MEDSPRING_WITH_BULLET the suite times
# medspring alone.
add_library(medspring_benchsuite STATIC solver_bench.cpp realtime_bench.cpp roofline.cpp)
target_include_directories(medspring_benchsuite PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
find_package(OpenMP REQUIRED)
target_link_libraries(medspring_benchsuite PUBLIC medspring_realtime PRIVATE medspring_options OpenMP::OpenMP_CXX)
target_compile_definitions(medspring_benchsuite PUBLIC MEDSPRING_WITH_BULLET=$<BOOL:${MEDSPRING_WITH_BULLET}>)
if(MEDSPRING_WITH_BULLET)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet)
  target_sources(medspring_benchsuite PRIVATE bullet_peer.cpp)
  target_link_libraries(medspring_benchsuite PRIVATE PkgConfig::BULLET)
endif()
