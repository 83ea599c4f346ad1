# One library per pipeline stage; dependencies run one way:
# core <- mesh <- image <- segment
#      <- mesh <- model <- solve <- interact
add_subdirectory(core)
add_subdirectory(mesh)
add_subdirectory(image)
add_subdirectory(segment)
add_subdirectory(model)
add_subdirectory(solve)
add_subdirectory(interact)
add_subdirectory(medial)
