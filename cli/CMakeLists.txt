add_executable(nfp
  main.cc
  calibrate_command.cc
  capture_args.cc
  check_command.cc
  codec_commands.cc
  data_command.cc
  data_lookup.cc
  demo_command.cc
  plan_command.cc
  export_command.cc
  illuminance_command.cc
  import_command.cc
  process_command.cc
  progress.cc
  render_command.cc
  report.cc
  resample_command.cc
  simulate_command.cc
  table1_command.cc
  view_command.cc)
target_include_directories(nfp PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(nfp PRIVATE nfp::acquisition nfp::calibration nfp::resample nfp::codec nfp::render nfp::pipeline nfp::plan nfp::photometry nfp::viewer nfp::io CLI11::CLI11 nlohmann_json::nlohmann_json nfp_warnings)

# nfp finds its data (presets, scenes, rigs) beside itself once installed
# (cli/data_lookup.h), else in the source tree it was built from. Only
# data_lookup.cc sees the paths, so changing them recompiles one file.
include(GNUInstallDirs)
set(NFP_INSTALL_DATADIR "${CMAKE_INSTALL_DATADIR}/nearfield")
file(RELATIVE_PATH nfp_data_from_bin "${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}"
     "${CMAKE_INSTALL_PREFIX}/${NFP_INSTALL_DATADIR}")
set_source_files_properties(data_lookup.cc PROPERTIES COMPILE_DEFINITIONS
  "NFP_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\";NFP_DATA_FROM_BIN=\"${nfp_data_from_bin}\"")

install(TARGETS nfp RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/configs/ DESTINATION ${NFP_INSTALL_DATADIR}/configs
        FILES_MATCHING PATTERN "*.yaml")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/sim_rigs/ DESTINATION ${NFP_INSTALL_DATADIR}/sim_rigs
        FILES_MATCHING PATTERN "*.yaml")
