# The benchmark suite shared by `medspring bench` and bench/bench_solve. Bullet (the peer
# engine) is private to bullet_peer.cpp.
find_package(PkgConfig REQUIRED)
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet)
add_library(medspring_benchsuite STATIC solver_bench.cpp bullet_peer.cpp)
target_include_directories(medspring_benchsuite PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(medspring_benchsuite PUBLIC medspring_interact PRIVATE PkgConfig::BULLET medspring_options)
