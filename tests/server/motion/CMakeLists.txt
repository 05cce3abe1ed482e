ans_add_test(motion_test
  SOURCES action_test.cpp gmm_test.cpp model_test.cpp bound_model_test.cpp unseen_noise_test.cpp
  DEPS ans_motion Eigen3::Eigen)
