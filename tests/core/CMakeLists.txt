# Unit tests of the firmware core (doctest). Fast: no sleeps, simulated clocks.
# The devices and the world around the core are the emulator's (sg_sim_world).
file(GLOB SG_CORE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(sg_core_tests ${SG_CORE_TEST_SOURCES})
target_link_libraries(sg_core_tests PRIVATE sg_sim_world sg_core sg_doctest)
target_compile_options(sg_core_tests PRIVATE ${SG_WARNINGS})
add_test(NAME core_unit COMMAND sg_core_tests)
