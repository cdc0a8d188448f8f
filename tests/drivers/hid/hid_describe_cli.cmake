# Runs `tactus hid describe` on each golden descriptor and compares its JSON with the expectation,
# then checks that a malformed descriptor gives exactly one stderr line and a non-zero exit.
foreach(name boot_mouse gamepad_report_ids vendor_64_byte)
  execute_process(COMMAND ${TACTUS} hid describe ${DATA}/${name}.bin
                  OUTPUT_VARIABLE out ERROR_VARIABLE err RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "tactus hid describe ${name}.bin failed (${rc}): ${err}")
  endif()
  file(READ ${DATA}/${name}.json want)
  string(JSON same EQUAL "${out}" "${want}")
  if(NOT same)
    message(FATAL_ERROR "tactus hid describe ${name}.bin printed\n${out}\nexpected\n${want}")
  endif()
endforeach()

execute_process(COMMAND ${TACTUS} hid describe ${DATA}/malformed_truncated.bin
                OUTPUT_VARIABLE out ERROR_VARIABLE err RESULT_VARIABLE rc)
if(rc EQUAL 0)
  message(FATAL_ERROR "a malformed descriptor exited 0")
endif()
string(REGEX MATCHALL "\n" newlines "${err}")
list(LENGTH newlines lines)
if(NOT lines EQUAL 1 OR NOT err MATCHES "^tactus hid: .*byte 40: ")
  message(FATAL_ERROR "expected one line naming byte 40 on stderr, got:\n${err}")
endif()
