# The interactive viewer: GLFW window, OpenGL 3.3, Dear ImGui (Debian's libimgui-dev carries the
# GLFW and OpenGL3 backends), over the library's real-time loop.
find_package(glfw3 REQUIRED)
find_package(OpenGL REQUIRED COMPONENTS OpenGL)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
add_library(medspring_viewer STATIC
  viewer.cpp
)
target_link_libraries(medspring_viewer PUBLIC medspring_render medspring_realtime
  PRIVATE glfw PkgConfig::IMGUI OpenGL::OpenGL Threads::Threads medspring_options)
