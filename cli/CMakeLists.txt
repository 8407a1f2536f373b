add_executable(nfp
  main.cc
  codec_commands.cc
  demo_command.cc
  report.cc)
target_include_directories(nfp PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(nfp PRIVATE nfp::codec nfp::io CLI11::CLI11 nlohmann_json::nlohmann_json nfp_warnings)
