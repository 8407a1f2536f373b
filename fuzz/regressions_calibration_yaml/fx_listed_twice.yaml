%YAML 1.2
---
format: nfp-calibration
format_version: 1
lens_model: k1k2
rig_model: free_poses
choice: "lens k1k2: the last rung that lowered the held-out RMS by more than 0.2 % with every new coefficient above 2.0 sigma and the distortion monotonic; rig free_poses (parametric gantry not tried: fewer than 3 positions seen)"
image_width: 320
image_height: 240
camera_matrix: {rows: 3, cols: 3, dt: d, data: [346.9029853397454, 0, 165.78584063576267, 0, 346.9110099894698, 115.17889036940254, 0, 0, 1]}
distortion_coefficients: {rows: 1, cols: 12, dt: d, data: [-0.13895201421902453, 0.04928333987170638, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]}
nominal_gantry:
  arm_length_m: 1
  center_in_luminaire_m: {rows: 3, cols: 1, dt: d, data: [0, 0, 0]}
residuals:
  observations: 391
  degrees_of_freedom: 734
  rms_px: 0.05344974433206307
  sigma_px: 0.05516974527133828
  projection_sigma_px: 0.05867172294724515
  ray_sigma_mm: 0.15464477469996254
global_parameters:
  names: [fx, fy, cx, cy, k1, k2, fx]
  values: {rows: 1, cols: 7, dt: d, data: [346.9029853397454, 346.9110099894698, 165.78584063576267, 115.17889036940254, -0.13895201421902453, 0.04928333987170638, 1]}
positions:
  - index: 0
    latitude_deg: -90
    longitude_deg: 0
    used: true
    corners: 63
    rms_px: 0.04987595980696681
    rvec: {rows: 3, cols: 1, dt: d, data: [-0.0025516717246211584, -0.0048663662846009596, -1.5772139716447313]}
    tvec: {rows: 3, cols: 1, dt: d, data: [0.007978472640759317, 0.012153899624425138, 0.9959871951430284]}
  - index: 1
    latitude_deg: -19.471220634490695
    longitude_deg: 90
    used: false
    reason: "board not found (nominal tilt 71 deg)"
    corners: 0
  - index: 2
    latitude_deg: -19.471220634490695
    longitude_deg: 270
    used: false
    reason: "board not found (nominal tilt 71 deg)"
    corners: 0
ladder:
  - {lens: none, rig: free_poses, parameters: 4, train_rms_px: 0.17642917088958116, holdout_rms_px: 0.2341600832677121, seconds: 0.056863892, monotonic: true, accepted: true, verdict: "the first rung"}
  - {lens: k1, rig: free_poses, parameters: 5, train_rms_px: 0.05377182901716455, holdout_rms_px: 0.05398421901581786, max_significance: 90.80191156500679, seconds: 0.097827077, monotonic: true, accepted: true, verdict: "accepted: held-out RMS 0.2342 -> 0.0540 px (-76.9 %), new coefficients >= 90.8 sigma"}
  - {lens: k1k2, rig: free_poses, parameters: 6, train_rms_px: 0.05344974433206307, holdout_rms_px: 0.0537438597537787, max_significance: 2.9504776016562584, seconds: 0.103588642, monotonic: true, accepted: true, verdict: "accepted: held-out RMS 0.0540 -> 0.0537 px (-0.4 %), new coefficients >= 3.0 sigma"}
  - {lens: k1k2p, rig: free_poses, parameters: 8, train_rms_px: 0.053147136747713784, holdout_rms_px: 0.05391758917979407, max_significance: 0.31595970116239963, seconds: 0.103596687, monotonic: true, accepted: false, verdict: "rejected: held-out RMS 0.0537 -> 0.0539 px (0.3 %, needs < -0.2 %); p2 not significant (0.32 sigma <= 2.0)"}
