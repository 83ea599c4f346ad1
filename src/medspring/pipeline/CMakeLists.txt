# Each stage as a job on files (segment, medial, build, tune, render, pipeline, validate): what the CLI's
# subcommands and the Python module run. Without the renderer the figure jobs say so.
add_library(medspring_pipeline STATIC
  job_support.cpp
  phantom_job.cpp
  segment_job.cpp
  medial_job.cpp
  build_job.cpp
  tune_job.cpp
  pipeline_job.cpp
  validate_job.cpp
)
target_link_libraries(medspring_pipeline PUBLIC medspring_segment medspring_medial medspring_hybrid medspring_scenario
                      medspring_tune medspring_validate PRIVATE medspring_options)
if(MEDSPRING_BUILD_RENDER)
  target_sources(medspring_pipeline PRIVATE render_job.cpp)
  target_link_libraries(medspring_pipeline PUBLIC medspring_render)
else()
  target_sources(medspring_pipeline PRIVATE no_render_job.cpp)
endif()
