# PlatformIO's project component ("src"). build_src_filter is ignored by the
# espidf builder, so the image's main file is selected here from SG_IMAGE.
# The sources live in firmware/esp32/main (inside the project, so PlatformIO
# compiles them from the CMake code model like any component source).
set(SG_ESP32_DIR ${CMAKE_CURRENT_LIST_DIR}/../esp32)
if(NOT DEFINED SG_IMAGE)
  set(SG_IMAGE module)
endif()
if(NOT SG_IMAGE MATCHES "^(module|coordinator)$")
  message(FATAL_ERROR "SG_IMAGE must be 'module' or 'coordinator', not '${SG_IMAGE}'")
endif()
message(STATUS "syncgraph: building the ${SG_IMAGE} image")

idf_component_register(
  SRCS ${SG_ESP32_DIR}/main/${SG_IMAGE}_main.cpp ${SG_ESP32_DIR}/main/app_support.cpp
  INCLUDE_DIRS ${SG_ESP32_DIR}/main
  REQUIRES sg_esp32 sg_core)
