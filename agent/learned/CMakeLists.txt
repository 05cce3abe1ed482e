# The learned agent (Neural SLAM + global / local policies) for the shared agent stack. LibTorch only in
# ans_agent*.cpp (ans_agent_impl.h is private to them) and weights_slot.cpp; the other headers are plain C++.
# Skipped without LibTorch.
if(NOT TORCH_FOUND)
  return()
endif()
ans_add_library(ans_learned
  SOURCES inputs.cpp expert.cpp weights_slot.cpp ans_agent.cpp ans_agent_perceive.cpp ans_agent_act.cpp
  DEPS ans_policies ans_mapping ans_planning ans_networks
  PRIVATE_DEPS torch nlohmann_json::nlohmann_json)
