# The command-line tool (target medspring_cli, program `medspring`): thin wiring over the
# stages. Without the renderer or the viewer their subcommands say how to get them.
set(sources
  main.cpp
  cli_common.cpp
  cmd_segment.cpp
  cmd_phantom.cpp
  cmd_info.cpp
  cmd_demo.cpp
  cmd_bench.cpp
  cmd_loop_bench.cpp
  cmd_soak.cpp
  cmd_medial.cpp
  cmd_build.cpp
  cmd_simulate.cpp
  cmd_pipeline.cpp
  cmd_tune.cpp
  cmd_validate.cpp
)
set(libs medspring_pipeline medspring_validate medspring_benchsuite CLI11::CLI11 medspring_options)
if(MEDSPRING_BUILD_RENDER)
  list(APPEND sources cmd_render.cpp)
  list(APPEND libs medspring_render)
endif()
if(MEDSPRING_BUILD_VIEWER)
  list(APPEND sources cmd_view.cpp)
  list(APPEND libs medspring_viewer)
endif()
if(NOT MEDSPRING_BUILD_RENDER OR NOT MEDSPRING_BUILD_VIEWER)
  list(APPEND sources cmd_left_out.cpp)
endif()
add_executable(medspring_cli ${sources})
set_target_properties(medspring_cli PROPERTIES OUTPUT_NAME medspring)
target_link_libraries(medspring_cli PRIVATE ${libs})
target_compile_definitions(medspring_cli PRIVATE MEDSPRING_HAS_RENDER=$<BOOL:${MEDSPRING_BUILD_RENDER}>
                                                 MEDSPRING_HAS_VIEWER=$<BOOL:${MEDSPRING_BUILD_VIEWER}>)
