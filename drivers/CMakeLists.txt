# tactus::drivers — transports (libusb, termios, libevdev, hidapi), pure codecs, drivers, the
# supported-device table and the prober. Device-library types stay in src/.
tactus_add_library(NAME drivers SOURCES
  src/transport.cpp
  src/device_table.cpp
  src/falcon_protocol.cpp
  src/falcon_kinematics.cpp
  src/falcon.cpp
  src/usb_libusb.cpp
  src/serial_termios.cpp
  src/opengloves_protocol.cpp
  src/opengloves.cpp
  src/finger_force_limiter.cpp
  src/evdev_codec.cpp
  src/evdev_libevdev.cpp
  src/evdev_devices.cpp
  src/prober.cpp)
target_include_directories(tactus_drivers PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(tactus_drivers
  PUBLIC tactus::core
  PRIVATE PkgConfig::LIBUSB PkgConfig::HIDAPI PkgConfig::LIBEVDEV PkgConfig::LIBUDEV)

add_subdirectory(fuzz)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/hid/CMakeLists.txt)
  add_subdirectory(hid)
endif()
