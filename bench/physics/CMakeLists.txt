# Bullet's allocations inside physics steps (the reason the bodies step on their own thread):
# the program replaces malloc, which a sanitizer's runtime owns, so it is left out of those builds.
if(NOT TACTUS_SANITIZE)
  add_executable(physics_step_allocations step_allocations.cpp)
  target_link_libraries(physics_step_allocations PRIVATE tactus::physics)
  tactus_set_warnings(physics_step_allocations)
endif()

# The rigid-body engine comparison behind docs/physics.md: MuJoCo 2.2 against Bullet 3.24 (double
# precision) on the moving world's scenes. Built when both engines are installed (install-deps.sh
# installs them); only this program links MuJoCo.
# Debian's mujocoConfig.cmake names qhull's include folder, which libmujoco-dev does not pull in:
# the header and the library are found directly instead.
find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
find_library(MUJOCO_LIBRARY mujoco)
pkg_check_modules(BULLET64 QUIET IMPORTED_TARGET bullet-float64)
if(NOT MUJOCO_INCLUDE_DIR OR NOT MUJOCO_LIBRARY OR NOT BULLET64_FOUND)
  message(STATUS "physics_compare: not built (needs libmujoco-dev and libbullet-dev)")
  return()
endif()
add_executable(physics_compare physics_compare.cpp)
target_link_libraries(physics_compare PRIVATE ${MUJOCO_LIBRARY} PkgConfig::BULLET64 nlohmann_json::nlohmann_json)
tactus_set_warnings(physics_compare)
# Bullet's headers do not pass the project's warnings: include them as system headers.
get_target_property(_bullet_inc PkgConfig::BULLET64 INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(physics_compare SYSTEM PRIVATE ${_bullet_inc} ${MUJOCO_INCLUDE_DIR})
add_test(NAME physics_compare.quick COMMAND physics_compare --quick)
set_tests_properties(physics_compare.quick PROPERTIES LABELS "bench")
