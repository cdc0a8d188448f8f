# The HID half of tactus::drivers: the HID transport (hidapi/hidraw backend), the report-descriptor
# parser and field extractor, hid-recorder captures, the 5DT Data Glove Ultra and the generic HID glove.
target_sources(tactus_drivers PRIVATE
  src/hid_transport.cpp
  src/hid_descriptor.cpp
  src/hid_recorder.cpp
  src/hid_glove.cpp
  src/fivedt.cpp
  src/hid_generic_glove.cpp
  src/hid_feature.cpp)
target_include_directories(tactus_drivers PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                 $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(tactus_drivers PRIVATE PkgConfig::HIDAPI nlohmann_json::nlohmann_json Threads::Threads)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# Fuzz targets: libFuzzer binaries with clang and TACTUS_FUZZ=ON; always a plain executable that runs
# a bounded number of mutated inputs, so every build (and the sanitizer builds) exercises them.
add_subdirectory(fuzz)

if(TACTUS_BUILD_BENCH)
  add_subdirectory(bench)
endif()
