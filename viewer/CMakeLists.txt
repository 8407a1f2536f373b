# nfp::viewer: `nfp view`, the interactive viewer (issue 13): levels of
# detail of a .wlf, frames rendered by nfp::render for a browser page, and the
# loopback HTTP server that serves them (cpp-httplib, header only).
set(NFP_VIEWER_WEB ${CMAKE_CURRENT_SOURCE_DIR}/web)
set(NFP_VIEWER_ASSETS ${CMAKE_CURRENT_BINARY_DIR}/assets.cc)

# The page's WebAssembly renderer (viewer/wasm/: the same frame path compiled
# with Debian's emscripten, `scripts/setup.sh` without --demo installs it).
# AUTO: built when em++ is found, except in sanitizer and fuzzing builds;
# without it the page renders every frame on the server.
set(NFP_VIEWER_WASM AUTO CACHE STRING "Build the viewer's WebAssembly renderer: AUTO, ON or OFF")
find_program(NFP_EMCMAKE emcmake)
set(wasm_on OFF)
if(NFP_VIEWER_WASM STREQUAL "ON" OR (NFP_VIEWER_WASM STREQUAL "AUTO" AND NFP_EMCMAKE AND NOT NFP_SANITIZE AND NOT NFP_FUZZ))
  if(NOT NFP_EMCMAKE)
    message(FATAL_ERROR "NFP_VIEWER_WASM=ON needs emscripten (scripts/setup.sh installs it)")
  endif()
  set(wasm_on ON)
endif()
set(wasm_dir ${CMAKE_CURRENT_BINARY_DIR}/wasm)
set(wasm_outputs "")
if(wasm_on)
  # Node modules of Debian's emscripten (acorn) where a node from elsewhere does not look.
  set(wasm_env ${CMAKE_COMMAND} -E env NODE_PATH=/usr/share/nodejs)
  if(NOT EXISTS ${wasm_dir}/build.ninja)
    execute_process(COMMAND ${wasm_env} ${NFP_EMCMAKE} ${CMAKE_COMMAND} -S ${CMAKE_CURRENT_SOURCE_DIR}/wasm -B ${wasm_dir}
                            -G Ninja -DCMAKE_BUILD_TYPE=Release
                    RESULT_VARIABLE wasm_rc OUTPUT_QUIET)
    if(NOT wasm_rc EQUAL 0 AND NFP_VIEWER_WASM STREQUAL "ON")
      message(FATAL_ERROR "configuring viewer/wasm with emcmake failed (${wasm_rc})")
    elseif(NOT wasm_rc EQUAL 0)
      message(WARNING "configuring viewer/wasm with emcmake failed (${wasm_rc}): nfp view renders on the server only")
      set(wasm_on OFF)
    endif()
  endif()
endif()
if(wasm_on)
  set(wasm_outputs ${wasm_dir}/nfp_wasm.js ${wasm_dir}/nfp_wasm.wasm)
  # The inner build tracks its own sources; this target only asks it (a no-op when up to date).
  add_custom_target(nfp_wasm_build
    COMMAND ${wasm_env} ${CMAKE_COMMAND} --build ${wasm_dir}
    BYPRODUCTS ${wasm_outputs}
    COMMENT "Building the viewer's WebAssembly renderer (viewer/wasm, emscripten)")
endif()
message(STATUS "nfp view's WebAssembly renderer: ${wasm_on}")

add_custom_command(OUTPUT ${NFP_VIEWER_ASSETS}
  COMMAND ${CMAKE_COMMAND} -DOUT=${NFP_VIEWER_ASSETS} -DWEB=${NFP_VIEWER_WEB} -DWASM=${wasm_on} -DWASM_DIR=${wasm_dir}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake ${NFP_VIEWER_WEB}/index.html ${NFP_VIEWER_WEB}/viewer.js
          ${NFP_VIEWER_WEB}/viewer.css ${NFP_VIEWER_WEB}/render_worker.js ${wasm_outputs}
  COMMENT "Embedding the viewer page")

add_library(nfp_viewer
  catalog.cc
  frame_render.cc
  frames.cc
  levels.cc
  page_json.cc
  request.cc
  server.cc
  standalone.cc
  ${NFP_VIEWER_ASSETS})
add_library(nfp::viewer ALIAS nfp_viewer)
if(wasm_on)
  add_dependencies(nfp_viewer nfp_wasm_build)
endif()
target_include_directories(nfp_viewer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(nfp_viewer PRIVATE ${PROJECT_SOURCE_DIR})  # the internal viewer/*.h
target_link_libraries(nfp_viewer
  PUBLIC nfp::render nfp::photometry nfp::codec nfp::core
  PRIVATE PkgConfig::HTTPLIB nlohmann_json::nlohmann_json opencv_core opencv_imgproc Threads::Threads nfp_warnings)

nfp_add_test(viewer_test
  SOURCES levels_test.cc request_test.cc server_test.cc
  LIBS nfp::viewer nfp::codec nfp::synthetic PkgConfig::HTTPLIB nlohmann_json::nlohmann_json
  LABELS viewer)
