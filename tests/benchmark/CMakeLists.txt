# Google Benchmark micro-benchmarks (run by hand; `ans bench ...` is the user-facing benchmark).
find_package(benchmark REQUIRED)
add_executable(ans_render_bench render_bench.cpp)
target_compile_options(ans_render_bench PRIVATE ${ANS_WARNINGS})
target_link_libraries(ans_render_bench PRIVATE ans_render benchmark::benchmark embree TBB::tbb)
add_executable(ans_nav_bench nav_bench.cpp)
target_compile_options(ans_nav_bench PRIVATE ${ANS_WARNINGS})
target_link_libraries(ans_nav_bench PRIVATE ans_mapping ans_planning benchmark::benchmark)
