# End-to-end tests: the nfp binary on real files.
nfp_add_test(cli_test
  SOURCES cli_test.cc
  LIBS nfp::codec nfp::synthetic nfp::acquisition nfp::io nlohmann_json::nlohmann_json
  LABELS e2e)
if(TARGET cli_test)
  target_compile_definitions(cli_test PRIVATE NFP_BINARY="$<TARGET_FILE:nfp>"
    NFP_SIM_RIGS_DIR="${PROJECT_SOURCE_DIR}/sim_rigs"
    NFP_CALIBRATION_TESTDATA_DIR="${PROJECT_SOURCE_DIR}/calibration/testdata")
  add_dependencies(cli_test nfp)
endif()

# The pipeline end to end on small simulated captures of the three scenes.
nfp_add_test(pipeline_e2e_test
  SOURCES pipeline_e2e_test.cc
  LIBS nfp::pipeline nfp::resample nfp::acquisition nfp::codec nfp::io
  LABELS e2e)
if(TARGET pipeline_e2e_test)
  target_include_directories(pipeline_e2e_test PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(pipeline_e2e_test PRIVATE NFP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# cmake --install: the installed nfp finds its presets, scenes and rigs from any directory.
if(NFP_BUILD_TESTS)
  add_test(NAME CliInstall.FindsItsDataFromAnyDirectory
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR})
  set_tests_properties(CliInstall.FindsItsDataFromAnyDirectory PROPERTIES LABELS e2e)
endif()

# Sharded simulation on two local workers, merged byte-identical to one process (issue 16).
if(NFP_BUILD_TESTS)
  add_test(NAME CliShards.TwoWorkersMergeToTheOneProcessCapture
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/shard_test.sh $<TARGET_FILE:nfp> ${PROJECT_SOURCE_DIR})
  set_tests_properties(CliShards.TwoWorkersMergeToTheOneProcessCapture PROPERTIES LABELS e2e)
  add_test(NAME CliShards.TwoResampleWorkersMergeToTheOneProcessField
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/resample_shard_test.sh $<TARGET_FILE:nfp> ${PROJECT_SOURCE_DIR})
  set_tests_properties(CliShards.TwoResampleWorkersMergeToTheOneProcessField PROPERTIES LABELS e2e)
endif()
