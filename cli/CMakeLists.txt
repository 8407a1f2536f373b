add_executable(nfp
  main.cc
  calibrate_command.cc
  codec_commands.cc
  demo_command.cc
  process_command.cc
  progress.cc
  render_command.cc
  report.cc
  resample_command.cc
  scene_lookup.cc
  simulate_command.cc
  table1_command.cc
  view_command.cc)
target_include_directories(nfp PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(nfp PRIVATE nfp::acquisition nfp::calibration nfp::resample nfp::codec nfp::render nfp::pipeline nfp::viewer nfp::io CLI11::CLI11 nlohmann_json::nlohmann_json nfp_warnings)
target_compile_definitions(nfp PRIVATE NFP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
