# Evaluation metrics (Cov, %Cov, Succ, SPL) and the self-contained HTML report of `ans eval`.
ans_add_library(ans_eval
  SOURCES report.cpp compare.cpp
  DEPS ans_common ans_policies ans_nav ans_sim nlohmann_json::nlohmann_json)
