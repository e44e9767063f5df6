# ctest helper: builds TARGET in BUILD_DIR and passes only if the build FAILS
# and its output mentions EXPECT (so an unrelated breakage does not count).
execute_process(COMMAND ${CMAKE_COMMAND} --build ${BUILD_DIR} --target ${TARGET}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(rc EQUAL 0)
  message(FATAL_ERROR "${TARGET} compiled, but it must not: the real headers should reject it")
endif()
string(FIND "${out}${err}" "${EXPECT}" at)
if(at EQUAL -1)
  message(FATAL_ERROR "${TARGET} failed to build, but not because of ${EXPECT}:\n${out}${err}")
endif()
message(STATUS "${TARGET} fails to compile as it should (the error names ${EXPECT})")
