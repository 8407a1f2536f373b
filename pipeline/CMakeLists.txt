# nfp::pipeline: nfp process (stages with a content-hashed cache), its
# configuration, the error budget and the report (issue 6).
add_library(nfp_pipeline
  calibrate_stage.cc
  config.cc
  encode_options.cc
  encode_stage.cc
  error_budget.cc
  far_field.cc
  held_out.cc
  library_stages.cc
  photometric_calibration.cc
  pipeline.cc
  reference_stage.cc
  report.cc
  report_build.cc
  resample_stage.cc
  stage_cache.cc)
add_library(nfp::pipeline ALIAS nfp_pipeline)
target_include_directories(nfp_pipeline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(nfp_pipeline PRIVATE ${PROJECT_SOURCE_DIR})  # the internal pipeline/*.h
target_link_libraries(nfp_pipeline
  PUBLIC nfp::core nfp::codec nfp::acquisition nfp::calibration nfp::resample nlohmann_json::nlohmann_json
  PRIVATE nfp::render nfp::photometry nfp::viewer
  PRIVATE nfp::io PkgConfig::XXHASH nfp_warnings)

nfp_add_test(pipeline_test
  SOURCES config_test.cc error_budget_test.cc pipeline_test.cc stage_cache_test.cc
  LIBS nfp::pipeline nfp::photometry nfp::io nfp::viewer
  LABELS pipeline)
if(TARGET pipeline_test)
  target_compile_definitions(pipeline_test PRIVATE NFP_CONFIGS_DIR="${PROJECT_SOURCE_DIR}/configs"
                             NFP_SOURCE_DIR="${PROJECT_SOURCE_DIR}" NFP_FUZZ_DIR="${PROJECT_SOURCE_DIR}/fuzz")
  # fuzz/: the configuration fuzzer's seeds and regressions, replayed through its harness.
  target_include_directories(pipeline_test PRIVATE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/fuzz)
endif()
