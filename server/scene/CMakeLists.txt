ans_add_library(ans_scene
  SOURCES mesh.cpp
  DEPS ans_common)
