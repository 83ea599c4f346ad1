# `cmake --install build --prefix P`: the headers under P/include/medspring/, the shared
# library, its CMake package (find_package(medspring CONFIG)) and a pkg-config file, and the CLI.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# Implementation headers that no public header includes: the solvers' internals and the one
# bridge to ITK.
set(MEDSPRING_PRIVATE_HEADERS image/itk_bridge.hpp solve/solvers_impl.hpp solve/simd.hpp solve/spring_kernels.hpp
    solve/cholesky3.hpp solve/low_rank_correction.hpp)
set(excluded "")
foreach(h ${MEDSPRING_PRIVATE_HEADERS})
  list(APPEND excluded PATTERN ${h} EXCLUDE)
endforeach()
set(installed_stages core mesh image segment model solve interact medial hybrid scenario tune fem validate realtime pipeline api)
if(MEDSPRING_BUILD_RENDER)
  list(APPEND installed_stages render)
endif()
foreach(stage ${installed_stages})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/src/medspring/${stage} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/medspring
          FILES_MATCHING PATTERN "*.hpp" ${excluded})
endforeach()
install(FILES ${PROJECT_BINARY_DIR}/include/medspring/core/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/medspring/core)

install(FILES ${PROJECT_SOURCE_DIR}/src/medspring/medspring.hpp ${PROJECT_SOURCE_DIR}/src/medspring/medspring.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/medspring)

install(TARGETS medspring medspring_c EXPORT medspringTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS medspring_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(EXPORT medspringTargets NAMESPACE medspring:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/medspring)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/medspringConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/medspringConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/medspring)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/medspringConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/medspringConfig.cmake ${PROJECT_BINARY_DIR}/medspringConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/medspring)
# Relocatable: the prefix is found from where the .pc file lies.
file(RELATIVE_PATH MEDSPRING_PC_TO_PREFIX /p/${CMAKE_INSTALL_LIBDIR}/pkgconfig /p)
configure_file(${PROJECT_SOURCE_DIR}/cmake/medspring.pc.in ${PROJECT_BINARY_DIR}/medspring.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/medspring.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
