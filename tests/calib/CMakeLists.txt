ans_add_test(calib_test
  SOURCES log_test.cpp diagnose_test.cpp fit_test.cpp report_test.cpp base_fit_test.cpp mechanism.cpp mechanism_test.cpp mechanism_diagnose_test.cpp
  DEPS ans_calib opencv_core opencv_imgcodecs
  TIMEOUT 600)
