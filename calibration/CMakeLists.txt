# nfp::calibration: board detection (OpenCV), bundle adjustment with model
# selection and covariance (Ceres), and calibration.yaml (issue 4).
add_library(nfp_calibration
  bundle.cc
  calibrate.cc
  calibrate_capture.cc
  calibrate_ladder.cc
  calibrate_model.cc
  calibrate_result.cc
  calibrate_views.cc
  calibration.cc
  detect.cc)
add_library(nfp::calibration ALIAS nfp_calibration)
target_include_directories(nfp_calibration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(nfp_calibration
  PUBLIC nfp::core nfp::acquisition
  PRIVATE nfp::io Threads::Threads nfp_warnings)
# The solver (calibrate*.cc, bundle.cc): Ceres and calibrateCamera, private.
target_link_libraries(nfp_calibration PRIVATE Ceres::ceres opencv_core opencv_calib3d)
# Board detection (detect.cc): OpenCV, private.
target_link_libraries(nfp_calibration
  PRIVATE opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d opencv_aruco)

# Synthetic observations for the solver's tests and benchmark.
add_library(nfp_calibration_synthetic STATIC synthetic_views.cc)
target_link_libraries(nfp_calibration_synthetic PUBLIC nfp::calibration nfp::acquisition PRIVATE nfp_warnings)

nfp_add_test(calibration_solve_test
  SOURCES solve_model_test.cc calibrate_test.cc calibrate_capture_test.cc bundle_test.cc
  LIBS nfp::calibration nfp_calibration_synthetic Ceres::ceres opencv_core
  LABELS calibration)
if(NFP_BUILD_TESTS)
  target_compile_definitions(calibration_solve_test PRIVATE
    NFP_SCENES_DIR="${PROJECT_SOURCE_DIR}/configs/scenes" NFP_SIM_RIGS_DIR="${PROJECT_SOURCE_DIR}/sim_rigs")
endif()

nfp_add_test(calibration_test
  SOURCES calibration_test.cc
  LIBS nfp::calibration
  LABELS calibration)
if(NFP_BUILD_TESTS)
  # The calibration.yaml fuzzer's seeds and regressions, replayed through its harness.
  target_compile_definitions(calibration_test PRIVATE NFP_FUZZ_DIR="${PROJECT_SOURCE_DIR}/fuzz")
  target_include_directories(calibration_test PRIVATE ${PROJECT_SOURCE_DIR}/fuzz)
endif()

nfp_add_test(calibration_detect_test
  SOURCES detect_test.cc
  LIBS nfp::calibration nfp::acquisition nfp::io opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d opencv_aruco
  LABELS calibration)
if(NFP_BUILD_TESTS)
  target_compile_definitions(calibration_detect_test PRIVATE
    NFP_SCENES_DIR="${PROJECT_SOURCE_DIR}/configs/scenes" NFP_SIM_RIGS_DIR="${PROJECT_SOURCE_DIR}/sim_rigs")
endif()

# Real photographs (testdata/opencv_left and opencv_charuco, see their
# READMEs) against OpenCV's detectors and calibrateCamera(Charuco).
nfp_add_test(calibration_real_photos_test
  SOURCES real_photos_test.cc real_charuco_photos_test.cc
  LIBS nfp::calibration nfp::acquisition opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d opencv_aruco
  LABELS calibration)
if(NFP_BUILD_TESTS)
  target_compile_definitions(calibration_real_photos_test PRIVATE
    NFP_CALIBRATION_TESTDATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/testdata")
endif()

# Detection accuracy against the simulator's truth and time per image, on a
# capture directory (an evaluation tool: it reads truth/).
add_executable(nfp_detect_eval detect_eval.cc)
target_link_libraries(nfp_detect_eval PRIVATE nfp::calibration nfp::acquisition nfp::io nfp_warnings)
