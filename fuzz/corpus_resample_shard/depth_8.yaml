format: nfp-resample-shard
version: 1
shard: 1
shards: 3
grid: [8, 8, 8, 8]
channels: 1
uv_begin: 21
uv_end: 42
run: "{\"calibration\":\"nominal\",\"capture\":\"cap\",\"depth_cameras\":0,\"depth_layers\":32,\"depth_max_m\":0.0,\"depth_no_fill\":false,\"depth_open\":false,\"draws\":0,\"facts\":{\"depth_fill\":true,\"grid_support\":{\"camera_spacing_deg\":35.32110154422457,\"cameras\":12,\"finer_than_supported\":null,\"finest\":[16,8,16,16],\"pixel_footprint_mm\":5.7142857142857135,\"pixel_rays\":33304.68750000001,\"used\":[8,8,8,8]},\"method\":\"depth\",\"positions\":12,\"supports\":\"16x8x16x16 (3.33e+04 pixel rays from 12 cameras 35.3 deg apart, pixels 5.71 mm on the patch)\"},\"grid\":\"8x8x8x8\",\"patch\":\"opening\",\"seed\":1,\"spatial_subsamples\":0,\"subsamples\":2,\"triangulation\":\"angular\"}"
summary:
  seconds: 0.329032756
  read_seconds: 0.14656842099999998
  covered_cells: 1029
  uncovered_cells: 231
  outside_disk_cells: 84
  positions_used: 12
  saturated_px: 0
  calibration_draws: 0
  threads: 2
  depth:
    layer_m: [0, 0.009316770186335404, 0.018808777429467082, 0.028481012658227847, 0.038338658146964855, 0.04838709677419355, 0.05863192182410423, 0.06907894736842105, 0.07973421926910298]
    layer_counts: [590, 141, 253, 365, 276, 230, 664, 772, 658]
    undecided_pairs: 282
    sweep_cameras: 6
    camera_spacing_deg: 35.32110154422457
    range_from_data: true
    aperture: true
