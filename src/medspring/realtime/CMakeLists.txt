# The real-time loop: models stepped at a fixed rate on their own thread, driven by a device
# through a virtual coupling; lock-free commands in, triple-buffered positions out.
add_library(medspring_realtime STATIC
  clock.cpp
  device.cpp
  realtime_loop.cpp
)
target_link_libraries(medspring_realtime PUBLIC medspring_scenario Threads::Threads PRIVATE medspring_options)
