# The core built with the classic ESP32's capacity profile (sg/capacity.hpp),
# so the smaller chip's limits are exercised on the host: the same sources,
# another edge capacity, and the refusals a user meets when a table is too big.
file(GLOB SG_CORE_SMALL_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_SOURCE_DIR}/firmware/core/src/*.cpp
  ${CMAKE_SOURCE_DIR}/firmware/core/src/proto/*.cpp)
add_library(sg_core_esp32_profile STATIC ${SG_CORE_SMALL_SOURCES})
target_include_directories(sg_core_esp32_profile PUBLIC ${CMAKE_SOURCE_DIR}/firmware/core/include)
target_compile_definitions(sg_core_esp32_profile PUBLIC SG_CAPACITY_PROFILE=SG_CAPACITY_ESP32)
target_compile_options(sg_core_esp32_profile PRIVATE ${SG_WARNINGS} -fno-exceptions -fno-rtti -ffp-contract=off)

add_executable(sg_capacity_tests test_small_chip.cpp)
target_include_directories(sg_capacity_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests/core)
target_link_libraries(sg_capacity_tests PRIVATE sg_core_esp32_profile sg_doctest)
target_compile_options(sg_capacity_tests PRIVATE ${SG_WARNINGS})
add_test(NAME capacity_esp32_profile COMMAND sg_capacity_tests)
