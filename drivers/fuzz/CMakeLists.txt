# Fuzz targets for the Falcon, OpenGloves and evdev codecs. Each builds as a plain runner (any
# compiler; CTest runs a bounded count, registered in tests/drivers/CMakeLists.txt since testing is
# enabled after drivers/ is configured, so the sanitizer builds exercise them) and, with clang and
# TACTUS_FUZZ=ON, as a libFuzzer binary.
foreach(t falcon opengloves evdev)
  add_executable(tactus_fuzz_${t}_runner fuzz_${t}.cpp runner_${t}.cpp)
  target_link_libraries(tactus_fuzz_${t}_runner PRIVATE tactus::drivers)
  tactus_set_warnings(tactus_fuzz_${t}_runner)
  if(TACTUS_FUZZ AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    add_executable(tactus_fuzz_${t} fuzz_${t}.cpp)
    target_compile_options(tactus_fuzz_${t} PRIVATE -fsanitize=fuzzer)
    target_link_options(tactus_fuzz_${t} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(tactus_fuzz_${t} PRIVATE tactus::drivers)
  endif()
endforeach()
