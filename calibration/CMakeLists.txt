# nfp::calibration: board detection (OpenCV), bundle adjustment with model
# selection and covariance (Ceres), and calibration.yaml (issue 4).
add_library(nfp_calibration
  calibration.cc)
add_library(nfp::calibration ALIAS nfp_calibration)
target_include_directories(nfp_calibration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(nfp_calibration
  PUBLIC nfp::core nfp::acquisition
  PRIVATE nfp::io Threads::Threads nfp_warnings)

nfp_add_test(calibration_test
  SOURCES calibration_test.cc
  LIBS nfp::calibration
  LABELS calibration)
