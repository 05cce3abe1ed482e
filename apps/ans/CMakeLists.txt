# The `ans` program: one binary, git-style subcommands, on top of every layer.
add_executable(ans
  main.cpp
  cmd_scenes.cpp
  cmd_scenes_dataset.cpp
  cmd_bench.cpp
  cmd_bench_render.cpp
  cmd_discovery.cpp
  cmd_shm.cpp
  cmd_explore.cpp
  cmd_bench_sim.cpp
  cmd_bench_agent.cpp
  cmd_calib.cpp
  cmd_server.cpp
  cmd_agent.cpp
  cmd_eval.cpp
  cmd_bench_dds.cpp
  cmd_results.cpp)
target_compile_options(ans PRIVATE ${ANS_WARNINGS})
target_link_libraries(ans PRIVATE ans_common ans_scene CLI11::CLI11)
target_link_libraries(ans PRIVATE ans_nav)
target_link_libraries(ans PRIVATE ans_render)
target_link_libraries(ans PRIVATE ans_sim ans_policies ans_viz)
target_link_libraries(ans PRIVATE ans_dds)
target_link_libraries(ans PRIVATE ans_calib)
target_link_libraries(ans PRIVATE ans_sim_host ans_worker ans_eval)
# build/ans, where the README says it is.
set_target_properties(ans PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
# `ans trainer` needs LibTorch (trainer/); without it the command is left out.
if(TORCH_FOUND)
  target_sources(ans PRIVATE cmd_trainer.cpp)
  target_link_libraries(ans PRIVATE ans_trainer_service)
  target_compile_definitions(ans PRIVATE ANS_WITH_TRAINER=1)
endif()
# `--policy ans` (explore, eval, agent): the learned agent and the trainer link, with LibTorch only.
target_sources(ans PRIVATE learned_setup.cpp)
if(TORCH_FOUND)
  target_link_libraries(ans PRIVATE ans_learned ans_trainer_link)
  target_compile_definitions(ans PRIVATE ANS_WITH_LEARNED=1)
endif()
