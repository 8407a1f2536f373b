# nfp::render: views of a luminaire from its light field (compressed or
# dense), pictures of them, and the paper's Table 1 (issue 6, items 5, 7, 8).
# OpenCV (false colour, PNG encoding) and the ray tracer stay private.
add_library(nfp_render
  render.cc
  view.cc
  table1.cc)
add_library(nfp::render ALIAS nfp_render)
target_include_directories(nfp_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(nfp_render
  PUBLIC nfp::codec nfp::acquisition nfp::core
  PRIVATE nfp::io opencv_core opencv_imgproc opencv_imgcodecs PkgConfig::XXHASH Threads::Threads nfp_warnings)

nfp_add_test(render_test
  SOURCES render_test.cc table1_test.cc
  LIBS nfp::render nfp::synthetic nfp::io opencv_core opencv_imgcodecs
  LABELS render)
if(NFP_BUILD_TESTS)
  target_compile_definitions(render_test PRIVATE NFP_SCENES_DIR="${PROJECT_SOURCE_DIR}/configs/scenes")
endif()

# End to end: the nfp binary (defined later, in cli/) on real files.
nfp_add_test(render_cli_test
  SOURCES render_cli_test.cc
  LIBS nfp::codec nfp::synthetic nfp::io OpenImageIO::OpenImageIO opencv_core opencv_imgcodecs
  LABELS e2e)
if(TARGET render_cli_test)
  target_compile_definitions(render_cli_test PRIVATE NFP_BINARY="$<TARGET_FILE:nfp>")
  add_dependencies(render_cli_test nfp)
endif()
