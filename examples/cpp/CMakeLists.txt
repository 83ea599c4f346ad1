# A program that embeds medspring, built against an installed medspring:
#   cmake -S examples/cpp -B build-example -DCMAKE_PREFIX_PATH=<medspring's prefix>
#   cmake --build build-example && build-example/grasp_phantom
cmake_minimum_required(VERSION 3.20)
project(grasp_phantom LANGUAGES CXX)

find_package(medspring CONFIG REQUIRED)

add_executable(grasp_phantom grasp_phantom.cpp)
target_link_libraries(grasp_phantom PRIVATE medspring::medspring)
