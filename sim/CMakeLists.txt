# tactus::sim — simulated twins: each implements a driver's transport interface byte for byte.
tactus_add_library(NAME sim SOURCES
  src/falcon_twin.cpp
  src/opengloves_twin.cpp
  src/evdev_twin.cpp)
target_link_libraries(tactus_sim PUBLIC tactus::core tactus::drivers)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/hid/CMakeLists.txt)
  add_subdirectory(hid)
endif()
