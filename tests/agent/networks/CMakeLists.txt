if(NOT TORCH_FOUND)
  return()
endif()
ans_add_test(networks_test
  SOURCES networks_test.cpp spatial_test.cpp precision_test.cpp
  DEPS ans_networks ans_mapping
  TIMEOUT 120)
