add_executable(nfp
  main.cc
  calibrate_command.cc
  codec_commands.cc
  demo_command.cc
  progress.cc
  report.cc
  simulate_command.cc)
target_include_directories(nfp PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(nfp PRIVATE nfp::acquisition nfp::calibration nfp::codec nfp::io CLI11::CLI11 nlohmann_json::nlohmann_json nfp_warnings)
target_compile_definitions(nfp PRIVATE NFP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
