# The camera part of nfp::acquisition: lens model, poses, sensor; its library
# code needs Eigen and yaml-cpp only (through nfp::io); OpenCV is the reference
# in the tests.
target_sources(nfp_acquisition PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/camera.cc
  ${CMAKE_CURRENT_LIST_DIR}/sensor.cc)
nfp_add_test(acquisition_camera_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/camera_test.cc ${CMAKE_CURRENT_LIST_DIR}/sensor_test.cc
  LIBS nfp::acquisition opencv_core opencv_calib3d
  LABELS acquisition)
