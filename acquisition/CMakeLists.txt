# nfp::acquisition: the simulated gantry rig (issue 3). Library code needs
# Eigen and yaml-cpp (through nfp::io) and OpenCV's ArUco dictionaries
# (board.cc, private); OpenCV is otherwise the reference in the tests.
add_library(nfp_acquisition
  board.cc
  camera.cc
  capture.cc
  capture_import.cc
  capture_manifest.cc
  gantry.cc
  gantry_log.cc
  light_field.cc
  poses_yaml.cc
  positions_yaml.cc
  render.cc
  response_csv.cc
  rig.cc
  scene.cc
  sensor.cc
  sensor_defects.cc
  sobol.cc
  tracer.cc)
add_library(nfp::acquisition ALIAS nfp_acquisition)
target_include_directories(nfp_acquisition PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(nfp_acquisition
  PUBLIC nfp::core nfp::io
  PRIVATE opencv_core opencv_aruco Threads::Threads nfp_warnings)

nfp_add_test(acquisition_camera_test
  SOURCES camera_test.cc sensor_test.cc
  LIBS nfp::acquisition opencv_core opencv_calib3d
  LABELS acquisition)

nfp_add_test(acquisition_scene_test
  SOURCES scene_test.cc sobol_test.cc tracer_test.cc
  LIBS nfp::acquisition
  LABELS acquisition)

nfp_add_test(acquisition_rig_test
  SOURCES board_test.cc gantry_test.cc rig_test.cc
  LIBS nfp::acquisition opencv_core opencv_aruco opencv_calib3d opencv_imgproc
  LABELS acquisition)

nfp_add_test(acquisition_capture_test
  SOURCES capture_test.cc gantry_log_test.cc response_csv_test.cc
  LIBS nfp::acquisition opencv_core opencv_calib3d opencv_imgproc OpenImageIO::OpenImageIO
  LABELS acquisition)

if(NFP_BUILD_TESTS)
  target_compile_definitions(acquisition_scene_test PRIVATE NFP_SCENES_DIR="${PROJECT_SOURCE_DIR}/configs/scenes")
  target_compile_definitions(acquisition_rig_test PRIVATE NFP_SIM_RIGS_DIR="${PROJECT_SOURCE_DIR}/sim_rigs")
  target_compile_definitions(acquisition_capture_test PRIVATE
    NFP_SCENES_DIR="${PROJECT_SOURCE_DIR}/configs/scenes" NFP_SIM_RIGS_DIR="${PROJECT_SOURCE_DIR}/sim_rigs"
    NFP_FUZZ_DIR="${PROJECT_SOURCE_DIR}/fuzz" NFP_DOCS_DIR="${PROJECT_SOURCE_DIR}/docs")
  # The manifest fuzzer's seeds and regressions, replayed through its harness.
  target_include_directories(acquisition_capture_test PRIVATE ${PROJECT_SOURCE_DIR}/fuzz)
endif()
