add_library(nfp_codec
  codec.cc
  haar.cc
  photometry.cc
  slice.cc
  tree.cc
  wlf.cc)
add_library(nfp::codec ALIAS nfp_codec)
target_include_directories(nfp_codec PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(nfp_codec PUBLIC nfp::core PRIVATE ${NFP_ZSTD} PkgConfig::XXHASH Threads::Threads nfp_warnings)

nfp_add_test(codec_test
  SOURCES codec_test.cc haar_test.cc photometry_test.cc slice_test.cc tree_test.cc
  LIBS nfp::codec
  LABELS codec)
