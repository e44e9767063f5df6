# Host build of the ESP32 glue against the ESP-IDF API model (idf_model/), so
# that CI compiles every line of firmware/esp32/ with warnings as errors and
# behaviour-tests it against a recording fake (fake_idf.cpp).
#
# Variants compile the #if branches: each chip's pin map and serial transport,
# and both sides of the ESP-NOW send-callback guard (IDF 5.4 vs 5.5).
set(SG_ESP32_DIR ${CMAKE_CURRENT_SOURCE_DIR}/..)
file(GLOB SG_ESP32_GLUE_SOURCES CONFIGURE_DEPENDS ${SG_ESP32_DIR}/src/*.cpp)
file(GLOB SG_ESP32_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
get_filename_component(SG_FIRMWARE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
set(SG_CORE_INCLUDE ${SG_FIRMWARE_DIR}/core/include)

# The main files need the core's Module and Coordinator. They are always
# compiled; they are linked and run only once the core implements both.
set(SG_CORE_HAS_APPS OFF)
if(EXISTS ${SG_FIRMWARE_DIR}/core/src/coordinator.cpp AND
   EXISTS ${SG_FIRMWARE_DIR}/core/src/module.cpp)
  set(SG_CORE_HAS_APPS ON)
endif()

# name: variant suffix; target: SG_MODEL_TARGET_*; minor: ESP-IDF 5.<minor>
function(sg_esp32_variant name target minor)
  set(defs SG_MODEL_TARGET_${target}=1 SG_MODEL_IDF_MINOR=${minor})
  set(model_inc ${CMAKE_CURRENT_SOURCE_DIR}/idf_model/include)

  add_library(sg_esp32_glue_${name} STATIC ${SG_ESP32_GLUE_SOURCES})
  target_include_directories(sg_esp32_glue_${name} PUBLIC ${SG_ESP32_DIR}/include ${SG_CORE_INCLUDE})
  # The model plays the role of the IDF headers: system includes, as in IDF.
  target_include_directories(sg_esp32_glue_${name} SYSTEM PUBLIC ${model_inc})
  target_compile_definitions(sg_esp32_glue_${name} PUBLIC ${defs})
  # IDF builds C++ without exceptions and RTTI by default; so do we.
  target_compile_options(sg_esp32_glue_${name} PRIVATE ${SG_WARNINGS} -fno-exceptions -fno-rtti)

  # Both main files, compiled (not linked) against the core's headers.
  foreach(image module coordinator)
    add_library(sg_esp32_${image}_main_${name} OBJECT ${SG_ESP32_DIR}/main/${image}_main.cpp
                ${SG_ESP32_DIR}/main/app_support.cpp)
    target_link_libraries(sg_esp32_${image}_main_${name} PRIVATE sg_esp32_glue_${name})
    target_compile_options(sg_esp32_${image}_main_${name} PRIVATE ${SG_WARNINGS} -fno-exceptions -fno-rtti)
  endforeach()

  add_library(sg_esp32_fake_${name} STATIC ${CMAKE_CURRENT_SOURCE_DIR}/fake_idf.cpp)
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

  if(SG_CORE_HAS_APPS AND TARGET sg_core AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_apps.cpp)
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
endfunction()

sg_esp32_variant(esp32 ESP32 5)
sg_esp32_variant(esp32s3 ESP32S3 5)
sg_esp32_variant(esp32c6 ESP32C6 5)
sg_esp32_variant(esp32_idf54 ESP32 4)
