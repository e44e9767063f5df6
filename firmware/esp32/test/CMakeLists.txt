# Host build of the ESP32 glue against the REAL ESP-IDF headers, so that CI
# compiles every line of firmware/esp32/ with warnings as errors against the
# declarations the chip build sees, and behaviour-tests it against a recording
# fake (fake_idf.cpp: function bodies with the real signatures).
#
# One chip: the ESP-IDF tree here is configured for the esp32c6 (the snapshot
# carries only that chip's soc/hal headers). The classic ESP32 and S3 host
# variants the old hand-written model allowed are gone on purpose: mixing C6
# headers with another chip's sdkconfig would test a combination no ESP-IDF
# build produces. Their pin maps and #if branches are plain constants checked
# by the ESP-IDF compile of that target (a full $IDF_PATH).
set(SG_ESP32_DIR ${CMAKE_CURRENT_SOURCE_DIR}/..)
file(GLOB SG_ESP32_GLUE_SOURCES CONFIGURE_DEPENDS ${SG_ESP32_DIR}/src/*.cpp)
file(GLOB SG_ESP32_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
get_filename_component(SG_FIRMWARE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
set(SG_CORE_INCLUDE ${SG_FIRMWARE_DIR}/core/include)

include(${CMAKE_CURRENT_SOURCE_DIR}/idf_tree.cmake)

if(NOT SG_IDF_FOUND)
  # One test that says why: no ESP-IDF found fails in CI and is skipped
  # locally; an ESP-IDF whose configure failed fails everywhere.
  string(REPLACE "\n" " " _reason "${SG_IDF_MISSING_REASON}")
  string(REPLACE "'" "" _reason "${_reason}")
  message(STATUS "ESP32 glue tests: no real ESP-IDF (${_reason})")
  if(SG_IDF_MISSING_IS_SKIP)
    set(_local_rc 77)
  else()
    set(_local_rc 1)
  endif()
  add_test(NAME esp32_glue_real_idf
           COMMAND sh -c "echo 'ESP32 glue tests need the real ESP-IDF headers: ${_reason}'; [ \"$CI\" = true ] && exit 1; exit ${_local_rc}")
  set_tests_properties(esp32_glue_real_idf PROPERTIES SKIP_RETURN_CODE 77)
  return()
endif()

# Named exceptions: ESP-IDF headers that cannot be used on the host, replaced
# by the few files in host_port/ (see the comment at the top of each):
#  - the FreeRTOS RISC-V port layer (portable/riscv: freertos/portmacro.h reads
#    CPU registers with inline assembly and needs the chip's spinlocks);
#  - newlib's platform layer (newlib/platform_include): the host's C library is
#    glibc, so newlib's <sys/reent.h>/<machine/endian.h> wrappers are replaced by
#    host_port/reent.h and host_port/machine/endian.h.
set(SG_IDF_HOST_INCLUDES "")
foreach(dir ${SG_IDF_INCLUDE_DIRS})
  if(NOT dir MATCHES "/components/freertos/FreeRTOS-Kernel/portable/riscv/" AND
     NOT dir MATCHES "/components/newlib/platform_include$")
    list(APPEND SG_IDF_HOST_INCLUDES ${dir})
  endif()
endforeach()
# Definitions that configure the chip's newlib/libstdc++ build, not ESP-IDF's API.
set(SG_IDF_HOST_DEFINES "")
foreach(def ${SG_IDF_DEFINES})
  if(NOT def MATCHES "^_GLIBCXX_" AND NOT def MATCHES "^_POSIX_READER_WRITER_LOCKS")
    list(APPEND SG_IDF_HOST_DEFINES ${def})
  endif()
endforeach()
message(STATUS "ESP32 glue tests: real ESP-IDF ${SG_IDF_VERSION} headers for ${SG_IDF_TARGET}")

set(SG_HOST_PORT ${CMAKE_CURRENT_SOURCE_DIR}/host_port)
add_library(sg_esp32_idf_headers INTERFACE)
target_include_directories(sg_esp32_idf_headers INTERFACE ${SG_IDF_CONFIG_DIR})
# The shims come first so they stand in for exactly the excluded headers; IDF
# headers are system headers, as ESP-IDF's own warnings are not ours to fix.
target_include_directories(sg_esp32_idf_headers SYSTEM INTERFACE ${SG_HOST_PORT} ${SG_HOST_PORT}/freertos
                           ${SG_IDF_HOST_INCLUDES})
target_compile_definitions(sg_esp32_idf_headers INTERFACE ${SG_IDF_HOST_DEFINES})

set(name ${SG_IDF_TARGET})
add_library(sg_esp32_glue_${name} STATIC ${SG_ESP32_GLUE_SOURCES})
target_include_directories(sg_esp32_glue_${name} PUBLIC ${SG_ESP32_DIR}/include ${SG_CORE_INCLUDE})
target_link_libraries(sg_esp32_glue_${name} PUBLIC sg_esp32_idf_headers)
# IDF builds C++ without exceptions and RTTI by default; so do we.
target_compile_options(sg_esp32_glue_${name} PRIVATE ${SG_WARNINGS} -fno-exceptions -fno-rtti)

# Both main files, compiled (not linked) against the core's headers.
foreach(image module coordinator)
  add_library(sg_esp32_${image}_main_${name} OBJECT ${SG_ESP32_DIR}/main/${image}_main.cpp
              ${SG_ESP32_DIR}/main/app_support.cpp)
  target_link_libraries(sg_esp32_${image}_main_${name} PRIVATE sg_esp32_glue_${name})
  target_compile_options(sg_esp32_${image}_main_${name} PRIVATE ${SG_WARNINGS} -fno-exceptions -fno-rtti)
endforeach()

add_library(sg_esp32_fake_${name} STATIC ${CMAKE_CURRENT_SOURCE_DIR}/fake_idf.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/fake_idf_system.cpp)
target_link_libraries(sg_esp32_fake_${name} PUBLIC sg_esp32_glue_${name})
target_include_directories(sg_esp32_fake_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(sg_esp32_fake_${name} PRIVATE ${SG_WARNINGS})

add_executable(sg_esp32_tests_${name} ${SG_ESP32_TESTS})
# sg_core for the protocol runtime (sealing radio frames in the round-trip test).
target_link_libraries(sg_esp32_tests_${name} PRIVATE sg_esp32_glue_${name} sg_esp32_fake_${name} sg_core sg_doctest)
# Same RTTI setting as the glue: the tests call virtuals of objects built
# with -fno-rtti, which UBSan's vptr check (test-asan) cannot verify.
target_compile_options(sg_esp32_tests_${name} PRIVATE ${SG_WARNINGS} -fno-rtti)
add_test(NAME esp32_glue_${name} COMMAND sg_esp32_tests_${name})

if(TARGET sg_core AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_apps.cpp)
  add_executable(sg_esp32_app_tests_${name} ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_apps.cpp
                 ${SG_ESP32_DIR}/main/app_support.cpp ${SG_ESP32_DIR}/main/module_main.cpp
                 ${SG_ESP32_DIR}/main/coordinator_main.cpp)
  target_compile_definitions(sg_esp32_app_tests_${name} PRIVATE SG_APP_UNDER_TEST=1)
  target_include_directories(sg_esp32_app_tests_${name} PRIVATE ${SG_ESP32_DIR}/main)
  target_link_libraries(sg_esp32_app_tests_${name} PRIVATE sg_esp32_glue_${name} sg_esp32_fake_${name}
                        sg_core sg_doctest)
  target_compile_options(sg_esp32_app_tests_${name} PRIVATE ${SG_WARNINGS} -fno-rtti)
  add_test(NAME esp32_apps_${name} COMMAND sg_esp32_app_tests_${name})
endif()

# The real headers catch a wrong type: the same call compiles with a uart_port_t
# and must fail with a plain int (the old model's typedef let that through).
foreach(variant enum int)
  add_library(sg_esp32_uart_port_${variant} OBJECT EXCLUDE_FROM_ALL
              ${CMAKE_CURRENT_SOURCE_DIR}/types/uart_port_call.cpp)
  target_link_libraries(sg_esp32_uart_port_${variant} PRIVATE sg_esp32_idf_headers)
  target_compile_options(sg_esp32_uart_port_${variant} PRIVATE ${SG_WARNINGS})
endforeach()
target_compile_definitions(sg_esp32_uart_port_int PRIVATE SG_PASS_INT_AS_UART_PORT=1)
add_test(NAME esp32_real_idf_accepts_uart_port_t
         COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target sg_esp32_uart_port_enum)
add_test(NAME esp32_real_idf_rejects_int_uart_port
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DTARGET=sg_esp32_uart_port_int
                 -DEXPECT=uart_port_t -P ${CMAKE_CURRENT_SOURCE_DIR}/types/expect_compile_error.cmake)

# The core-flags check of tools/idf_check.sh, on command lines with and without the flags.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_FOUND)
  add_test(NAME esp32_idf_core_flag_check
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/types/test_core_flag_check.py
                   ${SG_FIRMWARE_DIR}/../tools)
endif()
