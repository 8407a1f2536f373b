# The rig: calibration boards, the gantry, the rig file and the camera-poses file.
target_sources(nfp_acquisition PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/board.cc
  ${CMAKE_CURRENT_LIST_DIR}/gantry.cc
  ${CMAKE_CURRENT_LIST_DIR}/rig.cc
  ${CMAKE_CURRENT_LIST_DIR}/poses_yaml.cc)
# board.cc reads OpenCV's ArUco dictionaries; nothing of OpenCV is in a public header.
target_link_libraries(nfp_acquisition PRIVATE opencv_core opencv_aruco)
nfp_add_test(acquisition_rig_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/board_test.cc ${CMAKE_CURRENT_LIST_DIR}/gantry_test.cc
          ${CMAKE_CURRENT_LIST_DIR}/rig_test.cc
  LIBS nfp::acquisition opencv_core opencv_aruco opencv_calib3d opencv_imgproc
  LABELS acquisition)
if(TARGET acquisition_rig_test)
  target_compile_definitions(acquisition_rig_test PRIVATE NFP_SIM_RIGS_DIR="${PROJECT_SOURCE_DIR}/sim_rigs")
endif()
