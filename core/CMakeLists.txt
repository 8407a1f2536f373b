add_library(nfp_core
  base64.cc
  error.cc
  file_io.cc
  format.cc
  grid.cc
  patch.cc)
add_library(nfp::core ALIAS nfp_core)
target_include_directories(nfp_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(nfp_core PUBLIC Eigen3::Eigen PRIVATE nfp_warnings)

# The analytic light fields of synthetic.h, for tests, benchmarks and the
# fuzz seeds only: nfp itself does not link them.
add_library(nfp_synthetic STATIC synthetic.cc)
add_library(nfp::synthetic ALIAS nfp_synthetic)
target_link_libraries(nfp_synthetic PUBLIC nfp::core PRIVATE nfp_warnings)

nfp_add_test(core_test
  SOURCES base64_test.cc grid_test.cc patch_test.cc file_io_test.cc format_test.cc
  LIBS nfp::core
  LABELS core)
