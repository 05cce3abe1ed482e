ans_add_library(ans_scene
  SOURCES mesh.cpp loader.cpp
  DEPS ans_common
  PRIVATE_DEPS assimp::assimp opencv_core opencv_imgproc opencv_imgcodecs)
