# Tests of drivers/ and sim/: codecs against golden bytes, drivers against their twins, faults.
tactus_add_test(NAME tactus_drivers_tests
  SOURCES transport_test.cpp falcon_protocol_test.cpp falcon_kinematics_test.cpp falcon_twin_test.cpp opengloves_test.cpp evdev_test.cpp device_table_test.cpp prober_test.cpp
          evdev_alloc_test.cpp evdev_uinput_test.cpp support/alloc_counter.cpp
  LIBS tactus::drivers tactus::sim
  LABELS drivers)
# Some codec tests check the private conversions to kernel structs.
target_include_directories(tactus_drivers_tests PRIVATE ${PROJECT_SOURCE_DIR}/drivers/src ${CMAKE_CURRENT_SOURCE_DIR}/support)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/hid/CMakeLists.txt)
  add_subdirectory(hid)
endif()
