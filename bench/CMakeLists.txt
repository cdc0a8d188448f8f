# Each area's Google Benchmark executables (bench_core, bench_haptics, ...).
foreach(dir core haptics render drivers runtime)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
