ans_add_library(ans_sim
  SOURCES collision.cpp scene_model.cpp scene_set.cpp simulator.cpp habitat_dataset.cpp dataset_check.cpp mesh_folder.cpp
  DEPS ans_common ans_scene ans_nav ans_render ans_motion Eigen3::Eigen
  PRIVATE_DEPS opencv_core opencv_imgproc TBB::tbb)
