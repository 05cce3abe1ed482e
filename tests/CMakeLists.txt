# Tests mirror the source tree: tests/<dir>/<thing>_test.cpp, one executable per folder.
add_subdirectory(common)
add_subdirectory(server/scene)
add_subdirectory(server/render)
add_subdirectory(server/sim)
add_subdirectory(agent/policies)
if(ANS_BUILD_BENCHMARKS)
  add_subdirectory(benchmark)
endif()
