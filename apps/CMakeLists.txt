add_subdirectory(medspring)
