# scripts/slurm/ans-train.sbatch on a one-node Slurm the test starts itself (munged, slurmctld, slurmd; domain 218).
# Label slurm; needs root and Debian's slurm-wlm + munge (scripts/install-deps.sh), else it is skipped (exit 77).
add_test(NAME Slurm.OneNodeJobTrainsTwoRanksAndEvaluates
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.sh $<TARGET_FILE:ans> ${PROJECT_SOURCE_DIR})
math(EXPR slurm_timeout "300 * ${ANS_TEST_TIMEOUT_SCALE}")
set_tests_properties(Slurm.OneNodeJobTrainsTwoRanksAndEvaluates PROPERTIES
  LABELS slurm SKIP_RETURN_CODE 77 TIMEOUT ${slurm_timeout} WORKING_DIRECTORY ${PROJECT_BINARY_DIR}
  # Mostly waiting on its 30 s of training: started first (ctest runs costly tests first), beside the others.
  COST 1000)
