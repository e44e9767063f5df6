# The portable firmware core (firmware/core) as an ESP-IDF component. Its
# sources are globbed. No CONFIGURE_DEPENDS: ESP-IDF reads every component
# CMakeLists in script mode first, which rejects it (re-run configure after
# adding a core file).
set(SG_CORE_DIR ${CMAKE_CURRENT_LIST_DIR}/../../../core)
file(GLOB_RECURSE SG_CORE_SRCS ${SG_CORE_DIR}/src/*.cpp)
idf_component_register(SRCS ${SG_CORE_SRCS} INCLUDE_DIRS ${SG_CORE_DIR}/include)
# The tick's float path: -O2 regardless of the project's size optimisation.
# The law must give the same bits on the chip as on the host (the emulator and
# the host tests are the reference): ESP-IDF compiles in GNU mode, where GCC
# may fuse a*b+c into one rounding (the ESP32/S3 FPU has madd.s), so contraction
# is switched off, and fast-math is refused even if a project enables it
# globally. tools/idf_check.sh fails if a core source's IDF command lacks these.
target_compile_options(${COMPONENT_LIB} PRIVATE -O2 -ffp-contract=off -fno-fast-math)
# Capacities per chip (sg/capacity.hpp). PUBLIC: the glue and the main files
# must see the same object layout as the core's own sources.
string(TOUPPER "${IDF_TARGET}" SG_TARGET_UPPER)
if(IDF_TARGET MATCHES "^(esp32|esp32s3|esp32c6)$")
  target_compile_definitions(${COMPONENT_LIB} PUBLIC SG_CAPACITY_PROFILE=SG_CAPACITY_${SG_TARGET_UPPER})
else()
  message(FATAL_ERROR "syncgraph has no capacity profile for IDF_TARGET '${IDF_TARGET}' (firmware/core/include/sg/capacity.hpp)")
endif()
