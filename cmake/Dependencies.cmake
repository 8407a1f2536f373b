# Every external dependency, found once, in config mode with the versions Debian 12 ships.
find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(zstd 1.5 REQUIRED CONFIG)
find_package(PkgConfig REQUIRED)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash>=0.8)
# cpp-httplib is used header only (nfp view's loopback server); the .pc adds nothing we link.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib>=0.11)
find_package(CLI11 2.1 REQUIRED CONFIG)
find_package(nlohmann_json 3.11 REQUIRED CONFIG)
find_package(OpenImageIO 2.4 REQUIRED CONFIG)
find_package(yaml-cpp 0.7 REQUIRED CONFIG)
find_package(OpenCV 4.6 REQUIRED CONFIG COMPONENTS core imgproc imgcodecs calib3d aruco)
find_package(Ceres 2.1 REQUIRED CONFIG)
find_package(Threads REQUIRED)
if(NFP_BUILD_TESTS)
  find_package(GTest 1.12 REQUIRED CONFIG)
endif()
if(NFP_BUILD_BENCH)
  find_package(benchmark 1.7 REQUIRED CONFIG)
  # Debian's zfp-config.cmake runs find_package(OpenMP COMPONENTS C), which needs
  # the C language enabled; the project itself is C++ only.
  enable_language(C)
  find_package(zfp 1.0 REQUIRED CONFIG)
endif()

# zstd's config exports a shared and a static target; use the shared one.
if(TARGET zstd::libzstd_shared)
  set(NFP_ZSTD zstd::libzstd_shared)
else()
  set(NFP_ZSTD zstd::libzstd_static)
endif()
