ans_add_library(ans_common
  SOURCES log.cpp files.cpp text.cpp process.cpp
  DEPS Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE_DEPS ZLIB::ZLIB)
