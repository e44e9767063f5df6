# Benchmark of the core's per-tick law (prints JSON; not a test).
add_executable(sg_core_bench bench_core.cpp)
target_link_libraries(sg_core_bench PRIVATE sg_core)
target_compile_options(sg_core_bench PRIVATE ${SG_WARNINGS})
