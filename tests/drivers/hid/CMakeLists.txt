# HID tests: descriptor parser (golden descriptors, malformed ones), 5DT codec (golden bytes),
# drivers against their twins end to end (faults included), hid-recorder captures (one test per
# capture file), and the fuzz runners for a bounded number of inputs.
tactus_add_test(NAME tactus_hid_tests
  SOURCES hid_descriptor_test.cpp
  LIBS tactus::drivers tactus::sim
  LABELS drivers hid)
