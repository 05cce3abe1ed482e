if(NOT TORCH_FOUND)
  return()
endif()
ans_add_test(trainer_test
  SOURCES slam_memory_test.cpp metrics_test.cpp ppo_test.cpp training_test.cpp report_test.cpp
  DEPS ans_trainer
  TIMEOUT 120)
# The trainer service: streams, wire form, DDS traffic (domains 155-158), security (159), learner and process loop.
add_executable(trainer_peer trainer_peer.cpp)
target_compile_options(trainer_peer PRIVATE ${ANS_WARNINGS})
target_link_libraries(trainer_peer PRIVATE ans_trainer_service)
ans_add_test(trainer_service_test
  SOURCES streams_test.cpp wire_test.cpp trainer_dds_test.cpp learner_test.cpp trainer_security_test.cpp
    slam_pipeline_test.cpp
  DEPS ans_trainer_service ans_learned ans_sim ans_motion nlohmann_json::nlohmann_json
  TIMEOUT 120)
target_compile_definitions(trainer_service_test PRIVATE ANS_TRAINER_PEER="$<TARGET_FILE:trainer_peer>"
  ANS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(trainer_service_test trainer_peer)
# Data-parallel trainers: two ranks as threads over loopback Gloo (TCP ports picked free; no DDS).
ans_add_test(trainer_distributed_test
  SOURCES distributed_test.cpp
  DEPS ans_trainer ans_trainer_distributed
  TIMEOUT 120)
# Checkpoints under faults: kill -9 mid-save (the checkpoint_writer helper), full disk, read-only folder.
add_executable(checkpoint_writer checkpoint_writer.cpp)
target_compile_options(checkpoint_writer PRIVATE ${ANS_WARNINGS})
target_link_libraries(checkpoint_writer PRIVATE ans_trainer)
ans_add_test(checkpoint_fault_test
  SOURCES checkpoint_fault_test.cpp
  DEPS ans_trainer
  TIMEOUT 120)
target_compile_definitions(checkpoint_fault_test PRIVATE ANS_CHECKPOINT_WRITER="$<TARGET_FILE:checkpoint_writer>")
add_dependencies(checkpoint_fault_test checkpoint_writer)
# Learning over DDS with the real processes: ans server + ans agent --train + ans trainer (domain 160), a
# cluster of three servers that loses one (domain 185), and data-parallel trainer ranks (domain 195).
ans_add_test(trainer_process_test
  SOURCES trainer_processes_test.cpp cluster_test.cpp distributed_processes_test.cpp
  DEPS ans_common ans_service nlohmann_json::nlohmann_json
  TIMEOUT 180)
target_compile_definitions(trainer_process_test PRIVATE ANS_BIN="$<TARGET_FILE:ans>")
add_dependencies(trainer_process_test ans)
