# One library per pipeline stage; dependencies run one way:
# core <- mesh <- image <- segment
#              <- image <- medial <- hybrid
#      <- mesh <- model <- solve <- interact <- scenario <- render <- viewer
#                                      interact <- tune
#                 model <- hybrid
#                 model <- fem
#    fem, scenario, tune <- validate
#              image <- render
add_subdirectory(core)
add_subdirectory(mesh)
add_subdirectory(image)
add_subdirectory(segment)
add_subdirectory(model)
add_subdirectory(solve)
add_subdirectory(interact)
add_subdirectory(medial)
add_subdirectory(hybrid)
add_subdirectory(scenario)
add_subdirectory(tune)
add_subdirectory(fem)
add_subdirectory(validate)
add_subdirectory(render)
add_subdirectory(viewer)
