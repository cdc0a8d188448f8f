# cmake --install: the tactus executable, headers, udev rules and an exported CMake package
# (find_package(Tactus) gives tactus::core, tactus::haptics, ...).
include(CMakePackageConfigHelpers)
get_property(_tactus_targets GLOBAL PROPERTY TACTUS_EXPORTED_TARGETS)
install(TARGETS ${_tactus_targets} EXPORT TactusTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(TACTUS_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/Tactus)
install(EXPORT TactusTargets NAMESPACE tactus:: DESTINATION ${TACTUS_CMAKE_DIR})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/TactusConfig.cmake.in
                              ${CMAKE_CURRENT_BINARY_DIR}/TactusConfig.cmake
                              INSTALL_DESTINATION ${TACTUS_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/TactusConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/TactusConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/TactusConfigVersion.cmake
        DESTINATION ${TACTUS_CMAKE_DIR})
