# udev rules for every supported device, installed where udev reads packaged rules.
set(TACTUS_UDEV_RULES_DIR "lib/udev/rules.d" CACHE STRING
    "Where cmake --install puts 70-tactus.rules (relative to the prefix, or absolute)")
install(FILES 70-tactus.rules DESTINATION ${TACTUS_UDEV_RULES_DIR})
