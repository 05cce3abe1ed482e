# Batched Embree rendering. Public headers (camera.h, frame_batch.h, render_scene.h, renderer.h) include neither
# Embree nor TBB; those stay private to the .cpp files.
ans_add_library(ans_render
  SOURCES bench_scene.cpp camera.cpp frame_batch.cpp render_device.cpp render_scene.cpp renderer.cpp shade_avx512.cpp
  DEPS ans_common ans_scene Eigen3::Eigen
  PRIVATE_DEPS embree TBB::tbb)
# No errno from sqrt and no FP-trap semantics let GCC if-convert and vectorise the per-packet shading loops (the
# renderer never reads errno or FP exception flags).
target_compile_options(ans_render PRIVATE -fno-math-errno -fno-trapping-math)
