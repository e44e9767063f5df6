# Protocol tests: the C++ codec and runtime against the vectors the Python
# codec wrote (protocol/vectors), plus seeded property tests.
add_executable(sg_proto_tests test_main.cpp test_vectors.cpp test_table_vectors.cpp test_runtime.cpp test_property.cpp)
target_link_libraries(sg_proto_tests PRIVATE sg_core sg_doctest)
target_include_directories(sg_proto_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(sg_proto_tests PRIVATE ${SG_WARNINGS})
target_compile_definitions(sg_proto_tests PRIVATE SG_PROTO_VECTORS="${CMAKE_SOURCE_DIR}/protocol/vectors")
add_test(NAME protocol_codec COMMAND sg_proto_tests)
