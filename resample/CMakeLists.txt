# nfp::resample: calibrated camera pixels onto the light-field grid (issue 5).
# OpenCV (Subdiv2D, imgproc) and OpenImageIO (EXR frames) are private.
add_library(nfp_resample
  camera_response.cc
  depth.cc
  depth_image.cc
  grid_support.cc
  engines.cc
  image_window.cc
  photometry.cc
  resample.cc
  shard.cc
  triangulation.cc)
add_library(nfp::resample ALIAS nfp_resample)
target_include_directories(nfp_resample PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(nfp_resample PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(nfp_resample
  PUBLIC nfp::core nfp::acquisition nfp::calibration
  PRIVATE nfp::io opencv_core opencv_imgproc OpenImageIO::OpenImageIO Threads::Threads nfp_warnings)

nfp_add_test(resample_test
  SOURCES depth_image_test.cc grid_support_test.cc photometry_test.cc resample_test.cc shard_test.cc
  LIBS nfp::resample nfp::io OpenImageIO::OpenImageIO
  LABELS resample)
if(NFP_BUILD_TESTS)
  target_include_directories(resample_test PRIVATE ${PROJECT_SOURCE_DIR})
endif()
nfp_add_test(camera_response_test
  SOURCES camera_response_test.cc
  LIBS nfp::resample nfp::io
  LABELS resample photometric)
if(NFP_BUILD_TESTS)
  target_include_directories(camera_response_test PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(camera_response_test PRIVATE
    NFP_SCENES_DIR="${PROJECT_SOURCE_DIR}/configs/scenes" NFP_SIM_RIGS_DIR="${PROJECT_SOURCE_DIR}/sim_rigs"
    NFP_RESAMPLE_TESTDATA="${CMAKE_CURRENT_SOURCE_DIR}/testdata")
endif()
if(NFP_BUILD_TESTS)
  target_compile_definitions(resample_test PRIVATE NFP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    NFP_SCENES_DIR="${PROJECT_SOURCE_DIR}/configs/scenes" NFP_SIM_RIGS_DIR="${PROJECT_SOURCE_DIR}/sim_rigs"
    NFP_RESAMPLE_TESTDATA="${CMAKE_CURRENT_SOURCE_DIR}/testdata")
endif()
