ans_add_test(ans_render_tests
  SOURCES batch_test.cpp camera_test.cpp depth_test.cpp golden_test.cpp render_scene_test.cpp shading_test.cpp
  DEPS ans_render opencv_core opencv_imgproc opencv_imgcodecs)
target_compile_definitions(ans_render_tests PRIVATE ANS_RENDER_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
