format: nfp-resample-shard
version: 1
shard: 0
shards: 2
grid: [4, 4, 8, 8]
channels: 1
uv_begin: 0
uv_end: 8
run: "{\"calibration\":\"nominal\",\"capture\":\"cap\",\"depth_cameras\":0,\"depth_layers\":32,\"depth_max_m\":0.0,\"depth_no_fill\":false,\"depth_open\":false,\"draws\":0,\"facts\":{\"depth_fill\":true,\"grid_support\":{\"camera_spacing_deg\":35.32110154422457,\"cameras\":12,\"finer_than_supported\":null,\"finest\":[16,8,16,16],\"pixel_footprint_mm\":5.7142857142857135,\"pixel_rays\":33304.68750000001,\"used\":[4,4,8,8]},\"method\":\"interpolate\",\"positions\":12,\"supports\":\"16x8x16x16 (3.33e+04 pixel rays from 12 cameras 35.3 deg apart, pixels 5.71 mm on the patch)\"},\"grid\":\"4x4x8x8\",\"patch\":\"opening\",\"seed\":1,\"spatial_subsamples\":0,\"subsamples\":2,\"triangulation\":\"angular\"}"
summary:
  seconds: 0.151156981
  read_seconds: 0.060981552
  covered_cells: 387
  uncovered_cells: 93
  outside_disk_cells: 32
  positions_used: 12
  saturated_px: 0
  calibration_draws: 0
  threads: 2
