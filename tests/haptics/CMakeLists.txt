tactus_add_test(NAME haptics_tests SOURCES
  bvh_test.cpp
  world_test.cpp
  hard_cases_test.cpp
  limiter_test.cpp
  stability_test.cpp
  replay_test.cpp
  cache_test.cpp
  friction_predict_test.cpp
  LIBS tactus::haptics)

# Replaces global operator new to count allocations: its own executable.
tactus_add_test(NAME haptics_alloc_tests SOURCES alloc_test.cpp LIBS tactus::haptics)
