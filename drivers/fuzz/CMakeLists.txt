# Fuzz targets for the Falcon, OpenGloves and evdev codecs. Each builds as a plain runner (any
# compiler; CTest runs a bounded count, registered in tests/drivers/CMakeLists.txt since testing is
# enabled after drivers/ is configured, so the sanitizer builds exercise them) and, with clang and
# TACTUS_FUZZ=ON, as a libFuzzer binary.
set(_codec_sources_falcon ${PROJECT_SOURCE_DIR}/drivers/src/falcon_protocol.cpp
                          ${PROJECT_SOURCE_DIR}/drivers/src/falcon_kinematics.cpp)
set(_codec_sources_opengloves ${PROJECT_SOURCE_DIR}/drivers/src/opengloves_protocol.cpp)
set(_codec_sources_evdev ${PROJECT_SOURCE_DIR}/drivers/src/evdev_codec.cpp)
foreach(t falcon opengloves evdev)
  add_executable(tactus_fuzz_${t}_runner fuzz_${t}.cpp runner_${t}.cpp)
  target_link_libraries(tactus_fuzz_${t}_runner PRIVATE tactus::drivers)
  tactus_set_warnings(tactus_fuzz_${t}_runner)
  if(TACTUS_FUZZ AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    # The codec sources are compiled into the libFuzzer binary with -fsanitize=fuzzer, so libFuzzer
    # sees their coverage (the tactus_drivers library is built without it).
    add_executable(tactus_fuzz_${t} fuzz_${t}.cpp ${_codec_sources_${t}} ${PROJECT_SOURCE_DIR}/drivers/src/transport.cpp)
    target_include_directories(tactus_fuzz_${t} PRIVATE ${PROJECT_SOURCE_DIR}/drivers/include ${PROJECT_SOURCE_DIR}/drivers/src)
    target_compile_options(tactus_fuzz_${t} PRIVATE -fsanitize=fuzzer)
    target_link_options(tactus_fuzz_${t} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(tactus_fuzz_${t} PRIVATE tactus::core)
  endif()
endforeach()
