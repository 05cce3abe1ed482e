ans_add_test(calib_test
  SOURCES log_test.cpp diagnose_test.cpp fit_test.cpp report_test.cpp base_fit_test.cpp mechanism.cpp mechanism_test.cpp mechanism_diagnose_test.cpp
    real_log_test.cpp real_encoder_log_test.cpp refine_test.cpp
  DEPS ans_calib opencv_core opencv_imgcodecs
  TIMEOUT 600)
target_compile_definitions(calib_test PRIVATE ANS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
