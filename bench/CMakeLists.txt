# Google Benchmark programs. zfp is the reference codec and is used only here.
# bytes_bench.cc (file sizes, needs SerializeWlf) joins once codec/wlf.cc lands.
add_executable(codec_bench codec_bench.cc bench_fields.cc bytes_bench.cc)
target_link_libraries(codec_bench PRIVATE nfp::codec zfp::zfp benchmark::benchmark_main nfp_warnings)

# Ray tracer speed against bare intersection on the same rays.
add_executable(acquisition_bench acquisition_bench.cc)
target_link_libraries(acquisition_bench PRIVATE nfp::acquisition benchmark::benchmark_main nfp_warnings)
target_compile_definitions(acquisition_bench PRIVATE NFP_SCENES_DIR="${PROJECT_SOURCE_DIR}/configs/scenes")
