# The Python module `medspring` for Debian's python3 (pybind11): the extension _medspring over
# the shared library, and the package around it. The build tree's build/python/ is importable
# as it is (PYTHONPATH=build/python); `cmake --install` puts the package into Python's path
# under the prefix (MEDSPRING_PYTHON_INSTALL_DIR).
set(PYBIND11_FINDPYTHON ON)
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)  # Debian's, which python3-numpy and pybind11 are for
endif()
find_package(pybind11 CONFIG REQUIRED)
set(MEDSPRING_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
    "Where `cmake --install` puts the Python package, under the prefix (Debian's layout)")

# NO_EXTRAS: no link-time optimisation, which would only slow the build of a thin binding.
pybind11_add_module(_medspring MODULE NO_EXTRAS medspring_module.cpp)
target_link_libraries(_medspring PRIVATE medspring medspring_options)
set(package ${PROJECT_BINARY_DIR}/python/medspring)
set_target_properties(_medspring PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${package}
                      INSTALL_RPATH "$ORIGIN/../../..")
configure_file(medspring/__init__.py ${package}/__init__.py COPYONLY)
install(TARGETS _medspring LIBRARY DESTINATION ${MEDSPRING_PYTHON_INSTALL_DIR}/medspring)
install(FILES medspring/__init__.py DESTINATION ${MEDSPRING_PYTHON_INSTALL_DIR}/medspring)

if(MEDSPRING_BUILD_TESTS)
  add_test(NAME Python.Pytest COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(Python.Pytest PROPERTIES LABELS quick TIMEOUT 600
                       ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;MEDSPRING_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/pytest_tmp")
endif()
