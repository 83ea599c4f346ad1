# One library per pipeline stage; dependencies run one way:
# core <- mesh <- image <- segment
add_subdirectory(core)
add_subdirectory(mesh)
add_subdirectory(image)
add_subdirectory(segment)
