# nfp::viewer: `nfp view`, the interactive viewer (issue 13): levels of
# detail of a .wlf, frames rendered by nfp::render for a browser page, and the
# loopback HTTP server that serves them (cpp-httplib, header only).
set(NFP_VIEWER_WEB ${CMAKE_CURRENT_SOURCE_DIR}/web)
set(NFP_VIEWER_ASSETS ${CMAKE_CURRENT_BINARY_DIR}/assets.cc)
add_custom_command(OUTPUT ${NFP_VIEWER_ASSETS}
  COMMAND ${CMAKE_COMMAND} -DOUT=${NFP_VIEWER_ASSETS} -DWEB=${NFP_VIEWER_WEB} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake ${NFP_VIEWER_WEB}/index.html ${NFP_VIEWER_WEB}/viewer.js
          ${NFP_VIEWER_WEB}/viewer.css
  COMMENT "Embedding the viewer page")

add_library(nfp_viewer
  catalog.cc
  frames.cc
  levels.cc
  request.cc
  server.cc
  ${NFP_VIEWER_ASSETS})
add_library(nfp::viewer ALIAS nfp_viewer)
target_include_directories(nfp_viewer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(nfp_viewer
  PUBLIC nfp::render nfp::photometry nfp::codec nfp::core
  PRIVATE PkgConfig::HTTPLIB nlohmann_json::nlohmann_json opencv_core opencv_imgproc Threads::Threads nfp_warnings)

nfp_add_test(viewer_test
  SOURCES levels_test.cc request_test.cc server_test.cc
  LIBS nfp::viewer nfp::codec nfp::synthetic PkgConfig::HTTPLIB nlohmann_json::nlohmann_json
  LABELS viewer)
