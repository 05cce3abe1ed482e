# Google Benchmark micro-benchmarks (run by hand; `ans bench ...` is the user-facing benchmark).
find_package(benchmark REQUIRED)
