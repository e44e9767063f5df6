# One CMake tree for everything compiled on the host: the firmware core, its
# tests, the emulator, the ESP32 glue against the real ESP-IDF headers, and benchmarks.
cmake_minimum_required(VERSION 3.20)
# SG_EMULATOR_ONLY: only the firmware core and the emulator, with nothing but
# CMake and a C++17 compiler (no doctest, clang, sanitizer runtimes or RISC-V
# toolchain). This is what `pip install ./host` builds; `make build` builds everything.
option(SG_EMULATOR_ONLY "Build only the firmware core and syncgraph-emu (the Python package's build)" OFF)
if(SG_EMULATOR_ONLY)
  project(syncgraph LANGUAGES CXX)
else()
  project(syncgraph LANGUAGES C CXX)
endif()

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

# Warnings are errors for our own code; not in a package build, where a user's
# newer compiler may warn where ours does not, and a warning must not fail an install.
set(SG_WARNINGS -Wall -Wextra -Wshadow -Wnon-virtual-dtor -Wcast-align -Wformat=2)
if(NOT SG_EMULATOR_ONLY)
  list(APPEND SG_WARNINGS -Werror)
endif()

if(SG_EMULATOR_ONLY)
  add_subdirectory(firmware/core)
  add_subdirectory(sim_harness)
  return()
endif()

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
