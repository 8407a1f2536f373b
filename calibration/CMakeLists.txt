# nfp::calibration: board detection (OpenCV), bundle adjustment with model
# selection and covariance (Ceres), and calibration.yaml (issue 4).
add_library(nfp_calibration
  calibration.cc
  detect.cc)
add_library(nfp::calibration ALIAS nfp_calibration)
target_include_directories(nfp_calibration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(nfp_calibration
  PUBLIC nfp::core nfp::acquisition
  PRIVATE nfp::io Threads::Threads nfp_warnings)
# Board detection (detect.cc): OpenCV, private.
target_link_libraries(nfp_calibration
  PRIVATE opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d opencv_aruco)

nfp_add_test(calibration_detect_test
  SOURCES detect_test.cc
  LIBS nfp::calibration nfp::acquisition nfp::io opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d opencv_aruco
  LABELS calibration)
if(NFP_BUILD_TESTS)
  target_compile_definitions(calibration_detect_test PRIVATE
    NFP_SCENES_DIR="${PROJECT_SOURCE_DIR}/configs/scenes" NFP_SIM_RIGS_DIR="${PROJECT_SOURCE_DIR}/sim_rigs")
endif()

# Detection accuracy against the simulator's truth and time per image, on a
# capture directory (an evaluation tool: it reads truth/).
add_executable(nfp_detect_eval detect_eval.cc)
target_link_libraries(nfp_detect_eval PRIVATE nfp::calibration nfp::acquisition nfp::io nfp_warnings)
