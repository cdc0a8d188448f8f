# The rigid bodies (tactus::physics on Bullet) alone, and coupled to the haptic world through the
# runtime's BodyCoupling, stepped in turn on one thread so that every run is the same.
tactus_add_test(NAME physics_tests SOURCES physics_test.cpp coupling_test.cpp grasp_test.cpp pipeline_grasp_test.cpp
                LIBS tactus::physics tactus::haptics tactus::runtime)
