# Fuzz targets for the HID parsers and codecs. Each is always built as a plain runner
# (fuzz_<name>_run: bounded mutation of its seeds, any compiler); with TACTUS_FUZZ=ON and clang it is
# also built as a libFuzzer binary (fuzz_<name>) whose HID sources carry coverage instrumentation.
set(_hid_sources
  ${CMAKE_CURRENT_SOURCE_DIR}/../src/hid_transport.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/../src/hid_descriptor.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/../src/hid_recorder.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/../src/hid_glove.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/../src/fivedt.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/../src/hid_generic_glove.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/../src/hid_feature.cpp)

foreach(name hid_descriptor fivedt hid_recording hid_feature)
  add_executable(fuzz_${name}_run fuzz_${name}.cpp fuzz_main.cpp)
  target_link_libraries(fuzz_${name}_run PRIVATE tactus::drivers)
  tactus_set_warnings(fuzz_${name}_run)

  if(TACTUS_FUZZ AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    add_executable(fuzz_${name} fuzz_${name}.cpp ${_hid_sources}
                   ${PROJECT_SOURCE_DIR}/drivers/src/transport.cpp)
    target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../include
                                                    ${PROJECT_SOURCE_DIR}/drivers/include)
    target_link_libraries(fuzz_${name} PRIVATE tactus::core PkgConfig::HIDAPI nlohmann_json::nlohmann_json
                                               Threads::Threads)
    target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    tactus_set_warnings(fuzz_${name})
  endif()
endforeach()
