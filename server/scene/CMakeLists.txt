ans_add_library(ans_scene
  SOURCES mesh.cpp loader.cpp import_checks.cpp raw_import.cpp exporter.cpp manifest.cpp episodes.cpp mesh_builder.cpp textures.cpp layout.cpp furniture.cpp generator.cpp
  DEPS ans_common
  PRIVATE_DEPS assimp::assimp opencv_core opencv_imgproc opencv_imgcodecs)
# loader.cpp replaces assimp's aborting assertion handler; executables must export it for libassimp to call it.
target_link_options(ans_scene INTERFACE "LINKER:--export-dynamic-symbol=_ZN6Assimp17aiAssertViolationEPKcS1_i")
