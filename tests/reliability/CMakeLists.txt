# Reliability and security tests at the core level (doctest).
# The default ctest run is the small variant of every test; the full
# campaign is tools/reliability.sh (SG_REL_FULL=1), which also writes
# reliability-report.md from the figures each test measures.
file(GLOB SG_REL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(sg_reliability_tests ${SG_REL_SOURCES})
target_include_directories(sg_reliability_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests/core ${CMAKE_CURRENT_SOURCE_DIR})
# The synchronisation test runs on the emulator's world (plant, radio channel) with the unchanged core.
target_link_libraries(sg_reliability_tests PRIVATE sg_sim_world sg_core sg_doctest)
target_compile_options(sg_reliability_tests PRIVATE ${SG_WARNINGS})
add_test(NAME reliability_core COMMAND sg_reliability_tests)
set_tests_properties(reliability_core PROPERTIES TIMEOUT 600)
