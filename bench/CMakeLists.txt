add_subdirectory(core)
add_subdirectory(haptics)
add_subdirectory(render)
add_subdirectory(drivers)
