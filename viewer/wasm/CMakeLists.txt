# The page's renderer: the viewer's frame path (frame_render.cc, catalog.cc's
# levels and decodes, render::RenderView, the codec's .wlf reader and decode)
# compiled from the same sources to WebAssembly with Debian's emscripten.
# Configured by viewer/CMakeLists.txt (emcmake cmake -S viewer/wasm), never
# on its own; Eigen is header-only, xxhash is used as its header alone
# (XXH_INLINE_ALL), and zstd is left out (NFP_WLF_NO_ZSTD: the server sends
# uncompressed sections).
cmake_minimum_required(VERSION 3.20)
project(nfp_wasm CXX)
if(NOT EMSCRIPTEN)
  message(FATAL_ERROR "viewer/wasm builds with emscripten only (emcmake cmake)")
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
get_filename_component(repo "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)

add_executable(nfp_wasm
  module.cc
  ${repo}/core/error.cc
  ${repo}/core/file_io.cc
  ${repo}/core/format.cc
  ${repo}/core/grid.cc
  ${repo}/core/patch.cc
  ${repo}/codec/codec.cc
  ${repo}/codec/haar.cc
  ${repo}/codec/tree.cc
  ${repo}/codec/wlf.cc
  ${repo}/acquisition/camera.cc
  ${repo}/render/view.cc
  ${repo}/viewer/catalog.cc
  ${repo}/viewer/frame_render.cc
  ${repo}/viewer/levels.cc)
# Only xxhash.h from /usr/include: the rest of it is the host's, not emscripten's.
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/host_headers)
file(CREATE_LINK /usr/include/xxhash.h ${CMAKE_BINARY_DIR}/host_headers/xxhash.h COPY_ON_ERROR SYMBOLIC)
target_include_directories(nfp_wasm PRIVATE
  ${repo}/core/include ${repo}/codec/include ${repo}/acquisition/include ${repo}/render/include
  ${repo}/photometry/include ${repo}/viewer/include)
target_include_directories(nfp_wasm SYSTEM PRIVATE /usr/include/eigen3 ${CMAKE_BINARY_DIR}/host_headers)
target_compile_definitions(nfp_wasm PRIVATE NFP_WLF_NO_ZSTD XXH_INLINE_ALL)
target_compile_options(nfp_wasm PRIVATE -O3 -fexceptions -Wall -Wextra -Werror
  -include ${CMAKE_CURRENT_SOURCE_DIR}/compat.h)
target_link_options(nfp_wasm PRIVATE -O3 -fexceptions
  -sMODULARIZE=1 -sEXPORT_NAME=NfpWasm -sENVIRONMENT=worker,node -sALLOW_MEMORY_GROWTH=1
  -sEXPORTED_FUNCTIONS=_malloc,_free,_nfp_wasm_clear,_nfp_wasm_add_file,_nfp_wasm_set_colour_map,_nfp_wasm_render,_nfp_wasm_error,_nfp_wasm_result_bytes,_nfp_wasm_result_rgba,_nfp_wasm_result_size,_nfp_wasm_result_width,_nfp_wasm_result_height,_nfp_wasm_result_channels,_nfp_wasm_result_exposure,_nfp_wasm_result_eval_ms,_nfp_wasm_result_codes_ms,_nfp_wasm_max_level
  -sEXPORTED_RUNTIME_METHODS=UTF8ToString)
