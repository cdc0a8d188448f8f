# bench/<library>/ holds every benchmark of that library: the measurement engines behind
# `tactus bench haptics`, `tactus bench render` and `tactus bench physics` (libraries
# tactus::bench_haptics, tactus::bench_render and tactus::bench_physics, always built because the
# CLI links them) and the Google Benchmark executables bench_<library> (with TACTUS_BUILD_BENCH).
tactus_add_library(NAME bench_haptics SOURCES haptics/bench.cpp)
target_link_libraries(tactus_bench_haptics PUBLIC tactus::core tactus::haptics)

tactus_add_library(NAME bench_render SOURCES render/bench.cpp render/scenes.cpp)
# The engine drives GL directly (timer queries, glFinish) through the renderer's program wrapper.
target_include_directories(tactus_bench_render PRIVATE ${PROJECT_SOURCE_DIR}/render/src)
target_link_libraries(tactus_bench_render PUBLIC tactus::core tactus::render PRIVATE PkgConfig::EPOXY)

# The bodies' engine couples the physics to the haptic world as the session does (runtime's
# BodyCoupling).
tactus_add_library(NAME bench_physics SOURCES physics/bench.cpp)
target_link_libraries(tactus_bench_physics PUBLIC tactus::core PRIVATE tactus::physics tactus::haptics tactus::runtime)

if(TACTUS_BUILD_BENCH)
  foreach(dir core haptics render drivers runtime physics)
    add_subdirectory(${dir})
  endforeach()
endif()
