format: nearfield-capture
format_version: 1
simulated: true
rig:
  name: default
  type: two_axis_gantry
  arm_length_m: 1
  center_in_luminaire_m: [0, 0, 0]
camera:
  width_px: 320
  height_px: 240
  fx: 350
  fy: 350
  cx: 159.5
  cy: 119.5
  distortion: [-0.12, 0.050000000000000003, 0.00050000000000000001, -0.00029999999999999997, 0, 0, 0, 0, 0, 0, 0, 0]
sensor:
  pixel_pitch_um: 3.4500000000000002
  bit_depth: 12
  full_well_e: 10500
  gain_e_per_dn: 2.6000000000000001
  read_noise_e: 2.3999999999999999
  black_level_dn: 64
  responsivity: 150
  natural_vignetting: true
  vignetting_v1: 0
  vignetting_v2: 0
  png_sample_shift: 4
  channels: [R, G, B]
  luminance_frames: exr_float_dn
board:
  type: charuco
  squares_x: 10
  squares_y: 8
  marker_length_m: 0.037499999999999999
  dictionary: DICT_5X5_100
  square_length_m: 0.050000000000000003
  margin_m: 0.050000000000000003
  luminaire_from_board:
    rvec: [0, 0, 0]
    tvec_m: [-0.25, -0.20000000000000001, 0]
patches:
  - name: below
    origin_m: [-0.14999999999999999, 0.14999999999999999, 0]
    tangent: [1, 0, 0]
    normal: [0, 0, -1]
    width_m: 0.29999999999999999
    height_m: 0.29999999999999999
intrinsics:
  - {file: intrinsics/view_0000.png, exposure_s: 0.14999999999999999}
  - {file: intrinsics/view_0001.png, exposure_s: 0.14999999999999999}
  - {file: intrinsics/view_0002.png, exposure_s: 0.14999999999999999}
  - {file: intrinsics/view_0003.png, exposure_s: 0.14999999999999999}
  - {file: intrinsics/view_0004.png, exposure_s: 0.14999999999999999}
  - {file: intrinsics/view_0005.png, exposure_s: 0.14999999999999999}
positions:
  - index: 0
    latitude_deg: -90
    longitude_deg: 0
    target: {file: positions/0000/target.png, exposure_s: 0.14999999999999999}
    luminance:
      - {file: positions/0000/luminance_0.exr, exposure_s: 0.00050000000000000001}
      - {file: positions/0000/luminance_1.exr, exposure_s: 0.0040000000000000001}
      - {file: positions/0000/luminance_2.exr, exposure_s: 0.032000000000000001}
  - index: 1
    latitude_deg: -19.471220634490695
    longitude_deg: 90
    target: {file: positions/0001/target.png, exposure_s: 0.14999999999999999}
    luminance:
      - {file: positions/0001/luminance_0.exr, exposure_s: 0.00050000000000000001}
      - {file: positions/0001/luminance_1.exr, exposure_s: 0.0040000000000000001}
      - {file: positions/0001/luminance_2.exr, exposure_s: 0.032000000000000001}
  - index: 2
    latitude_deg: -19.471220634490695
    longitude_deg: 270
    target: {file: positions/0002/target.png, exposure_s: 0.14999999999999999}
    luminance:
      - {file: positions/0002/luminance_0.exr, exposure_s: 0.00050000000000000001}
      - {file: positions/0002/luminance_1.exr, exposure_s: 0.0040000000000000001}
      - {file: positions/0002/luminance_2.exr, exposure_s: 0.032000000000000001}
