# The default simulated rig: an Ashdown-style gantry around a ceiling lamp.
# Luminaire frame: z up, the lamp shines down (patch normal -z), so the camera
# visits the lower hemisphere. Format: acquisition/include/nfp/acquisition/rig.h.
format_version: 1
name: default
seed: 20260101

gantry:
  arm_length_m: 1.0                   # working distance to the gantry centre
  center_in_luminaire_m: [0, 0, 0]    # the camera looks here

positions:
  layout: equal_area                  # or lat_lon with lat_step_deg, lon_step_deg
  hemisphere: lower
  count: 80

# Rig errors, Gaussian {mean, sigma}, drawn once per rig from `seed`
# (jitter: per position and axis).
errors:
  azimuth_offset_deg: {mean: 0, sigma: 0.05}
  elevation_offset_deg: {mean: 0, sigma: 0.05}
  arm_length_error_m: {mean: 0, sigma: 0.002}
  mount_offset_m: {mean: [0, 0, 0], sigma: 0.003}    # in the arm frame
  mount_tilt_deg: {mean: [0, 0, 0], sigma: 0.3}      # rotation vector, arm frame
  jitter_deg: {mean: 0, sigma: 0.01}
  camera:                                            # true lens vs nominal
    focal_length_rel: {mean: 0, sigma: 0.005}
    principal_point_px: {mean: 0, sigma: 3}
    distortion_sigma: [0.01, 0.01, 0.0002, 0.0002]

# Nominal intrinsics (read provisionally by rig.cc until the camera module's
# ParseCameraIntrinsics lands). Distortion in OpenCV order k1 k2 p1 p2 k3 ...
camera:
  width_px: 640
  height_px: 480
  fx: 700
  fy: 700
  cx: 319.5
  cy: 239.5
  distortion: [-0.12, 0.05, 0.0005, -0.0003, 0.0]

# A 12-bit monochrome machine-vision sensor behind a photopic filter.
sensor:
  pixel_pitch_um: 3.45
  bit_depth: 12
  full_well_e: 10500
  gain_e_per_dn: 2.6
  read_noise_e: 2.4
  black_level_dn: 64
  # Electrons per second per cd/m^2 on axis (f/8 lens, QE and filter folded in).
  responsivity: 150
  natural_vignetting: true

# ChArUco target plate on the luminaire mount, face down in the plane of the
# lamp opening (z = 0), centred on the gantry axis; seen at every position in
# the target frame (lamp off). 0.5 m x 0.4 m, a white margin of one square.
board:
  type: charuco
  squares_x: 10
  squares_y: 8
  square_length_m: 0.05
  marker_length_m: 0.0375
  dictionary: DICT_5X5_100
  margin_m: 0.05
  white_reflectance: 0.85
  black_reflectance: 0.04
  luminaire_from_board:
    rvec: [0, 0, 0]                   # board z (into the board) = luminaire +z
    tvec_m: [-0.25, -0.2, 0]          # pattern centre on the axis

# Board views for intrinsic calibration, taken before mounting the camera.
intrinsics:
  views: 12
  distance_min_m: 0.6
  distance_max_m: 1.2
  max_tilt_deg: 45

exposures:
  target_s: 0.15                        # board frames: white at about 1500 DN
  luminance_s: [0.0005, 0.004, 0.032]   # bracket, x8 steps
