add_library(nfp_codec
  haar.cc
  tree.cc)
add_library(nfp::codec ALIAS nfp_codec)
target_include_directories(nfp_codec PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(nfp_codec PUBLIC nfp::core PRIVATE ${NFP_ZSTD} PkgConfig::XXHASH Threads::Threads nfp_warnings)

nfp_add_test(codec_test
  SOURCES haar_test.cc tree_test.cc
  LIBS nfp::codec
  LABELS codec)
