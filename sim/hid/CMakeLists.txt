# The HID half of tactus::sim: a simulated HID device with faults, and the glove twins on it.
target_sources(tactus_sim PRIVATE
  src/hid_sim_device.cpp
  src/hid_twins.cpp)
target_include_directories(tactus_sim PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
