# libFuzzer harnesses (NFP_FUZZ=ON, clang). scripts/fuzz.sh builds and runs them.

# Parses arbitrary bytes as a .wlf file, as found and with repaired checksums.
add_executable(wlf_reader_fuzzer wlf_reader_fuzzer.cc)
target_compile_options(wlf_reader_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(wlf_reader_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
target_include_directories(wlf_reader_fuzzer PRIVATE ${PROJECT_SOURCE_DIR}/codec)
target_link_libraries(wlf_reader_fuzzer PRIVATE nfp::codec PkgConfig::XXHASH nfp_warnings)

# Writes the seed corpus: make_wlf_corpus fuzz/corpus
add_executable(make_wlf_corpus make_wlf_corpus.cc)
target_link_libraries(make_wlf_corpus PRIVATE nfp::codec nfp::synthetic nfp_warnings)

# Parses arbitrary bytes as a .npy array.
add_executable(npy_reader_fuzzer npy_reader_fuzzer.cc)
target_compile_options(npy_reader_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(npy_reader_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(npy_reader_fuzzer PRIVATE nfp::io nfp_warnings)

# The YAML readers: arbitrary text as capture.yaml (in a temporary capture
# directory with empty frame files), as calibration.yaml, as a pipeline
# configuration, as positions.yaml (nfp plan's output) and as
# resample.shard.yaml (nfp resample --shard's manifest).
foreach(name capture_manifest calibration_yaml pipeline_config positions_yaml resample_shard)
  add_executable(${name}_fuzzer ${name}_fuzzer.cc)
  target_compile_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name}_fuzzer PRIVATE nfp_warnings)
endforeach()
target_link_libraries(capture_manifest_fuzzer PRIVATE nfp::acquisition)
target_link_libraries(calibration_yaml_fuzzer PRIVATE nfp::calibration)
target_link_libraries(pipeline_config_fuzzer PRIVATE nfp::pipeline)
target_link_libraries(positions_yaml_fuzzer PRIVATE nfp::acquisition)
target_link_libraries(resample_shard_fuzzer PRIVATE nfp::resample)

# nfp import's CSV gantry log reader.
add_executable(gantry_log_fuzzer gantry_log_fuzzer.cc)
target_compile_options(gantry_log_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(gantry_log_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(gantry_log_fuzzer PRIVATE nfp::acquisition nfp_warnings)

# nfp import --response's CSV response-curve reader.
add_executable(response_csv_fuzzer response_csv_fuzzer.cc)
target_compile_options(response_csv_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(response_csv_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(response_csv_fuzzer PRIVATE nfp::acquisition nfp_warnings)

# The luminaire-file readers of nfp::photometry: arbitrary text as IES LM-63
# and as EULUMDAT, arbitrary bytes as a TM-25 ray file and as a Zemax binary
# source file.
foreach(name ies_reader ldt_reader tm25_reader zemax_source_reader)
  add_executable(${name}_fuzzer ${name}_fuzzer.cc)
  target_compile_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name}_fuzzer PRIVATE nfp::photometry nfp_warnings)
endforeach()

# nfp view's request parser: arbitrary text as an HTTP query.
add_executable(viewer_request_fuzzer viewer_request_fuzzer.cc)
target_compile_options(viewer_request_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(viewer_request_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(viewer_request_fuzzer PRIVATE nfp::viewer nfp_warnings)
