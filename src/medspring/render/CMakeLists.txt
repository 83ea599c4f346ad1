# Offscreen rendering (EGL, no display) of surfaces, skeletons and scenario frames as PNGs.
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
add_library(medspring_render STATIC
  scene_drawer.cpp
  offscreen_renderer.cpp
  figures.cpp
  slices.cpp
)
target_link_libraries(medspring_render PUBLIC medspring_scenario medspring_image PRIVATE OpenGL::OpenGL OpenGL::EGL medspring_options)
