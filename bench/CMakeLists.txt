# Google Benchmark programs. zfp is the reference codec and is used only here.
# bytes_bench.cc (file sizes, needs SerializeWlf) joins once codec/wlf.cc lands.
add_executable(codec_bench codec_bench.cc bench_fields.cc bytes_bench.cc)
target_link_libraries(codec_bench PRIVATE nfp::codec zfp::zfp benchmark::benchmark_main nfp_warnings)
