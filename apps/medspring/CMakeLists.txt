add_executable(medspring
  main.cpp
  cli_common.cpp
  cmd_segment.cpp
  cmd_phantom.cpp
  cmd_info.cpp
  cmd_demo.cpp
  cmd_bench.cpp
  cmd_soak.cpp
  cmd_medial.cpp
  cmd_build.cpp
  cmd_simulate.cpp
  cmd_pipeline.cpp
  cmd_tune.cpp
  cmd_render.cpp
  cmd_view.cpp
)
target_link_libraries(medspring PRIVATE medspring_segment medspring_medial medspring_hybrid medspring_scenario medspring_tune medspring_render medspring_viewer medspring_benchsuite CLI11::CLI11 medspring_options)
