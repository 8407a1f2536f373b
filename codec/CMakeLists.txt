add_library(nfp_codec
  blockwise.cc
  codec.cc
  haar.cc
  photometry.cc
  slice.cc
  tree.cc
  wlf.cc)
add_library(nfp::codec ALIAS nfp_codec)
target_include_directories(nfp_codec PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(nfp_codec PUBLIC nfp::core PRIVATE ${NFP_ZSTD} PkgConfig::XXHASH Threads::Threads nfp_warnings)

# wlf_test.cc uses wlf_testing.h (XXH64) and parses fuzz/regressions/ and the seeds in fuzz/corpus/.
nfp_add_test(codec_test
  SOURCES blockwise_test.cc codec_test.cc haar_test.cc photometry_test.cc slice_test.cc tree_test.cc wlf_test.cc
  LIBS nfp::codec nfp::synthetic PkgConfig::XXHASH
  LABELS codec)
if(TARGET codec_test)
  target_compile_definitions(codec_test PRIVATE
    NFP_WLF_REGRESSIONS_DIR="${PROJECT_SOURCE_DIR}/fuzz/regressions"
    NFP_WLF_CORPUS_DIR="${PROJECT_SOURCE_DIR}/fuzz/corpus")
endif()
