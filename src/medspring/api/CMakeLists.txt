# What programs that embed medspring call: Tissue (a model stepped with tools, in mm and N) and
# the C API over it and the real-time loop (medspring.h, built as libmedspring_c).
add_library(medspring_api STATIC
  tissue.cpp
)
target_link_libraries(medspring_api PUBLIC medspring_pipeline medspring_realtime PRIVATE medspring_options)
