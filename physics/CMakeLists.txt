# tactus::physics — the rigid bodies of a scene's `dynamics` on Bullet 3.24 in double precision
# (docs/physics.md says why Bullet). Depends on core only; Bullet's headers stay in src/.
pkg_check_modules(BULLET64 REQUIRED IMPORTED_TARGET bullet-float64)
tactus_add_library(NAME physics SOURCES src/physics_world.cpp)
target_link_libraries(tactus_physics PUBLIC tactus::core PRIVATE PkgConfig::BULLET64)
# Bullet's headers do not pass the project's warnings: they are system headers here.
get_target_property(_bullet_inc PkgConfig::BULLET64 INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(tactus_physics SYSTEM PRIVATE ${_bullet_inc})
