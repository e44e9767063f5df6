# One CMake tree for everything compiled on the host: the firmware core, its
# tests, the emulator, the ESP32 glue against the real ESP-IDF headers, and benchmarks.
cmake_minimum_required(VERSION 3.20)
project(syncgraph LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(SG_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(SG_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings are errors for our own code.
set(SG_WARNINGS -Wall -Wextra -Wshadow -Wnon-virtual-dtor -Wcast-align -Wformat=2 -Werror)

enable_testing()

find_path(DOCTEST_INCLUDE_DIR doctest/doctest.h PATHS /usr/include ${CMAKE_SOURCE_DIR}/.deps/usr/include)
if(NOT DOCTEST_INCLUDE_DIR)
  message(FATAL_ERROR "doctest not found: run tools/ensure-system-deps.sh (Debian package doctest-dev)")
endif()
add_library(sg_doctest INTERFACE)
target_include_directories(sg_doctest SYSTEM INTERFACE ${DOCTEST_INCLUDE_DIR})

foreach(dir firmware/core sim_harness firmware/esp32/test tests/core tests/capacity tests/protocol tests/sim tests/reliability bench/core bench/emu)
  if(EXISTS ${CMAKE_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
