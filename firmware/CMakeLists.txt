# ESP-IDF project for both images (PlatformIO's espidf builder and plain
# idf.py read this file). Which image is built is chosen by SG_IMAGE
# (module | coordinator), passed by platformio.ini through
# board_build.cmake_extra_args; see src/CMakeLists.txt.
#
# This is NOT the host build: the host CMake tree starts at the repository root.
cmake_minimum_required(VERSION 3.16.0)

# The portable core and the ESP32 glue are IDF components. Append, never set:
# PlatformIO passes its own src/ component in this variable.
list(APPEND EXTRA_COMPONENT_DIRS ${CMAKE_CURRENT_LIST_DIR}/esp32/components)

include($ENV{IDF_PATH}/tools/cmake/project.cmake)
project(syncgraph)
