# libFuzzer harnesses (NFP_FUZZ=ON, clang). scripts/fuzz.sh builds and runs them.

# Parses arbitrary bytes as a .wlf file, as found and with repaired checksums.
add_executable(wlf_reader_fuzzer wlf_reader_fuzzer.cc)
target_compile_options(wlf_reader_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(wlf_reader_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
target_include_directories(wlf_reader_fuzzer PRIVATE ${PROJECT_SOURCE_DIR}/codec)
target_link_libraries(wlf_reader_fuzzer PRIVATE nfp::codec PkgConfig::XXHASH nfp_warnings)

# Writes the seed corpus: make_wlf_corpus fuzz/corpus
add_executable(make_wlf_corpus make_wlf_corpus.cc)
target_link_libraries(make_wlf_corpus PRIVATE nfp::codec nfp_warnings)
