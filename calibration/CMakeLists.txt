# nfp::calibration: board detection (OpenCV), bundle adjustment with model
# selection and covariance (Ceres), and calibration.yaml (issue 4).
add_library(nfp_calibration
  calibrate.cc
  calibration.cc)
add_library(nfp::calibration ALIAS nfp_calibration)
target_include_directories(nfp_calibration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(nfp_calibration
  PUBLIC nfp::core nfp::acquisition
  PRIVATE nfp::io Ceres::ceres opencv_core opencv_calib3d Threads::Threads nfp_warnings)

# Synthetic observations for the solver's tests and benchmark.
add_library(nfp_calibration_synthetic STATIC synthetic_views.cc)
target_link_libraries(nfp_calibration_synthetic PUBLIC nfp::calibration nfp::acquisition PRIVATE nfp_warnings)

nfp_add_test(calibration_solve_test
  SOURCES solve_model_test.cc calibrate_test.cc
  LIBS nfp::calibration nfp_calibration_synthetic Ceres::ceres
  LABELS calibration)
if(NFP_BUILD_TESTS)
  target_compile_definitions(calibration_solve_test PRIVATE NFP_SIM_RIGS_DIR="${PROJECT_SOURCE_DIR}/sim_rigs")
endif()

nfp_add_test(calibration_test
  SOURCES calibration_test.cc
  LIBS nfp::calibration
  LABELS calibration)
