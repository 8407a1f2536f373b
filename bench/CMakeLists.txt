# Google Benchmark programs. zfp is the reference codec and is used only here.
# bytes_bench.cc (file sizes, needs SerializeWlf) joins once codec/wlf.cc lands.
add_executable(codec_bench codec_bench.cc bench_fields.cc bytes_bench.cc)
target_link_libraries(codec_bench PRIVATE nfp::codec nfp::synthetic zfp::zfp benchmark::benchmark_main nfp_warnings)

# Ray tracer speed against bare intersection on the same rays.
add_executable(acquisition_bench acquisition_bench.cc)
target_link_libraries(acquisition_bench PRIVATE nfp::acquisition benchmark::benchmark_main nfp_warnings)
target_compile_definitions(acquisition_bench PRIVATE NFP_SCENES_DIR="${PROJECT_SOURCE_DIR}/configs/scenes")

# Calibration speed against accuracy on synthetic observations (docs/calibration.md).
add_executable(calibration_bench calibration_bench.cc)
target_link_libraries(calibration_bench PRIVATE nfp_calibration_synthetic opencv_core opencv_calib3d
                      benchmark::benchmark_main nfp_warnings)
target_compile_definitions(calibration_bench PRIVATE NFP_SIM_RIGS_DIR="${PROJECT_SOURCE_DIR}/sim_rigs")

# The true light field's noise, estimated and against a reference (scripts/truth_noise.py).
add_executable(truth_noise truth_noise.cc)
target_link_libraries(truth_noise PRIVATE nfp::acquisition nfp::pipeline nfp_warnings)
target_compile_definitions(truth_noise PRIVATE NFP_SCENES_DIR="${PROJECT_SOURCE_DIR}/configs/scenes")

# Illuminance maps from the tree against a dense-array baseline (docs/photometry.md).
add_executable(photometry_bench photometry_bench.cc)
target_link_libraries(photometry_bench PRIVATE nfp::photometry nfp::render benchmark::benchmark_main nfp_warnings)

# render::RenderView walking the tree against reading its dense decode (docs/viewer.md).
add_executable(render_bench render_bench.cc)
target_link_libraries(render_bench PRIVATE nfp::render nfp::synthetic benchmark::benchmark_main nfp_warnings)

# The blockwise encode against the whole-grid encode: time, memory, same bytes (docs/scaling.md).
add_executable(blockwise_encode blockwise_encode.cc)
target_link_libraries(blockwise_encode PRIVATE nfp::codec nfp::io nfp_warnings)
