add_library(nfp_io
  exr_atlas.cc
  image.cc
  npy.cc
  oiio_write.cc
  yaml.cc)
add_library(nfp::io ALIAS nfp_io)
target_include_directories(nfp_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# OpenImageIO appears in no public header; yaml-cpp does (yaml.h).
target_link_libraries(nfp_io PUBLIC nfp::core yaml-cpp PRIVATE OpenImageIO::OpenImageIO nfp_warnings)

# The tests read images back through OpenImageIO to check what was written.
nfp_add_test(io_test
  SOURCES npy_test.cc exr_atlas_test.cc yaml_test.cc
  LIBS nfp::io OpenImageIO::OpenImageIO
  LABELS io)
