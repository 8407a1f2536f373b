cmake_minimum_required(VERSION 3.25)
# Line tables only (-g1: backtraces, ASan reports and perf still name file and
# line) instead of RelWithDebInfo's full -g: GCC generates the same code, and
# the Ceres and Eigen units compile in about a third less CPU time
# (calibrate_result.cc: 28.1 s with -g, 18.4 s with -g1, 18.1 s without).
# A cache default, set before project() so that it wins over CMake's own:
# -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g -DNDEBUG" brings full -g back.
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g1 -DNDEBUG" CACHE STRING "Flags for RelWithDebInfo builds")
project(nearfield VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(NFP_WERROR "Treat warnings as errors (CI turns this on)" OFF)
option(NFP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(NFP_FUZZ "Build libFuzzer harnesses (needs clang)" OFF)
option(NFP_BUILD_BENCH "Build Google Benchmark programs" ON)
option(NFP_BUILD_TESTS "Build GoogleTest suites" ON)

include(cmake/Dependencies.cmake)
include(cmake/Warnings.cmake)

if(NFP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

if(NFP_FUZZ)
  # Every library gets coverage instrumentation and the sanitizers; only the
  # harnesses in fuzz/ link libFuzzer itself (-fsanitize=fuzzer).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

if(NFP_BUILD_TESTS)
  enable_testing()
  include(GoogleTest)
  # Header-only helpers shared by test suites (tests/support/include/nfp/test_support/).
  add_library(nfp_test_support INTERFACE)
  target_include_directories(nfp_test_support INTERFACE ${PROJECT_SOURCE_DIR}/tests/support/include)
endif()

# nfp_add_test(NAME SOURCES... LIBS ... LABELS ...): one GoogleTest binary, its cases registered with CTest.
function(nfp_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT NFP_BUILD_TESTS)
    return()
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} nfp_test_support GTest::gtest GTest::gtest_main nfp_warnings)
  gtest_discover_tests(${name} PROPERTIES LABELS "${ARG_LABELS}" DISCOVERY_TIMEOUT 60)
endfunction()

# Dependencies point one way; see the table in README.md.
add_subdirectory(core)
add_subdirectory(codec)
add_subdirectory(io)
add_subdirectory(acquisition)
add_subdirectory(render)
add_subdirectory(calibration)
add_subdirectory(resample)
add_subdirectory(plan)
add_subdirectory(photometry)
add_subdirectory(pipeline)
add_subdirectory(viewer)
add_subdirectory(cli)
if(NFP_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(NFP_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(NFP_FUZZ)
  add_subdirectory(fuzz)
endif()
