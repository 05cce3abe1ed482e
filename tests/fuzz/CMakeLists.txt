# Fuzz targets for every parser of outside input (docs/RELIABILITY.md "Fuzzing"). Each is a libFuzzer entry point
# (LLVMFuzzerTestOneInput) built two ways:
# - normal builds: linked with driver.cpp, a standalone main; ctest replays the seeds and corpus/<name>/ and then
#   mutates them a fixed number of times (Fuzz.<name>);
# - ANS_FUZZ=ON (clang, scripts/fuzz.sh, its own build folder): linked with -fsanitize=fuzzer, the whole build
#   under ASan + UBSan.
# ctest runs a fixed number of mutations per target (RUNS: about 2-4 s each on the 2-core dev machine), so a run
# tries the same inputs on every machine.
function(ans_add_fuzzer name)
  cmake_parse_arguments(ARG "" "RUNS" "DEPS" ${ARGN})
  if(ANS_FUZZ)
    add_executable(${name} ${name}.cpp libfuzzer_seeds.cpp)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${name} ${name}.cpp driver.cpp)
  endif()
  target_compile_options(${name} PRIVATE ${ANS_WARNINGS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/generated)
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  set_property(GLOBAL APPEND PROPERTY ANS_FUZZERS ${name})
  if(NOT ANS_FUZZ)
    set(corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    set(args --runs ${ARG_RUNS})
    if(EXISTS ${corpus})
      list(APPEND args ${corpus})
    endif()
    add_test(NAME Fuzz.${name} COMMAND ${name} ${args} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(Fuzz.${name} PROPERTIES TIMEOUT 120 LABELS fuzz)
  endif()
endfunction()

ans_add_fuzzer(calib_log_fuzz RUNS 30000 DEPS ans_calib)
ans_add_fuzzer(motion_model_fuzz RUNS 100000 DEPS ans_motion)
ans_add_fuzzer(manifest_fuzz RUNS 40000 DEPS ans_scene)
ans_add_fuzzer(episodes_fuzz RUNS 40000 DEPS ans_scene ZLIB::ZLIB)
ans_add_fuzzer(mesh_loader_fuzz RUNS 3000 DEPS ans_scene)
ans_add_fuzzer(service_requests_fuzz RUNS 500000 DEPS ans_service ans_idl)
ans_add_fuzzer(weights_chunks_fuzz RUNS 300000 DEPS ans_trainer_link ans_idl)
if(TORCH_FOUND)
  ans_add_fuzzer(trainer_intake_fuzz RUNS 30000 DEPS ans_trainer ans_trainer_link ans_idl)
  target_compile_definitions(trainer_intake_fuzz PRIVATE ANS_FUZZ_LEARNER=1)
else()  # scripts/fuzz.sh builds without LibTorch: the wire part only
  ans_add_fuzzer(trainer_intake_fuzz RUNS 30000 DEPS ans_trainer_link ans_idl)
endif()
get_property(fuzzers GLOBAL PROPERTY ANS_FUZZERS)
add_custom_target(fuzzers DEPENDS ${fuzzers})
