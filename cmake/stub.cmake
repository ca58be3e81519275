# Writes the Python package's stub STUB_OUT from STUB_IN (python/pupilxt/__init__.pyi): each line
# "    # fields: NAME" becomes the attributes the binding makes from that parameter table, as
# `PUPILXT schema --stub NAME` prints them from the table. Run by the build (cmake -P).
file(READ "${STUB_IN}" text)
string(REGEX MATCHALL "\n    # fields: [a-z-]+\n" marks "${text}")
if(NOT marks)
  message(FATAL_ERROR "${STUB_IN}: no '    # fields: NAME' line")
endif()
foreach(mark IN LISTS marks)
  string(REGEX REPLACE "\n    # fields: ([a-z-]+)\n" "\\1" name "${mark}")
  execute_process(COMMAND "${PUPILXT}" schema --stub "${name}" OUTPUT_VARIABLE lines RESULT_VARIABLE status
                  ERROR_VARIABLE error)
  if(NOT status EQUAL 0 OR lines STREQUAL "")
    message(FATAL_ERROR "${STUB_IN}: the fields of '${name}': ${error}")
  endif()
  string(REPLACE "${mark}" "\n${lines}" text "${text}")
endforeach()
file(WRITE "${STUB_OUT}.tmp" "${text}")
file(RENAME "${STUB_OUT}.tmp" "${STUB_OUT}")
