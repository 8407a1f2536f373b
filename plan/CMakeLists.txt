# nfp::plan: adaptive gantry positions from a first, sparse pass (issue 11).
add_library(nfp_plan plan.cc)
add_library(nfp::plan ALIAS nfp_plan)
target_include_directories(nfp_plan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(nfp_plan
  PUBLIC nfp::core nfp::acquisition nfp::calibration nfp::resample
  PRIVATE nfp_warnings)

nfp_add_test(plan_test
  SOURCES plan_test.cc
  LIBS nfp::plan nfp::io
  LABELS plan)
if(NFP_BUILD_TESTS)
  target_include_directories(plan_test PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(plan_test PRIVATE
    NFP_SCENES_DIR="${PROJECT_SOURCE_DIR}/configs/scenes" NFP_SIM_RIGS_DIR="${PROJECT_SOURCE_DIR}/sim_rigs"
    NFP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
