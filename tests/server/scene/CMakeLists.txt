ans_add_test(scene_test
  SOURCES loader_test.cpp generator_test.cpp exporter_test.cpp episodes_test.cpp manifest_test.cpp
  DEPS ans_scene opencv_core opencv_imgcodecs)
