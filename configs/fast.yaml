# nfp process preset "fast": a quick look (coarse grid, nearest camera, no calibration draws).
# Every key is documented in docs/pipeline.md; unknown keys are errors.
format_version: 1
name: fast
grid: {u: 8, v: 8, kappa: 16, lambda: 16}     # per axis, powers of two
# patches: [opening]                          # default: every patch in capture.yaml
calibrate:
  lens: k1k2p           # none, k1, k1k2, k1k2p, k1k2pk3, rational, thin_prism, or auto (the ladder)
  rig: free_poses         # free_poses, parametric_gantry, or auto
  holdout_folds: 5
  robust_loss_scale_px: 1.0
  min_corners: 12
  refine_corners: true
resample:
  method: nearest       # nearest, interpolate, splat, depth (docs/resample.md)
  subsamples: 1         # stratified sub-samples per cell and axis
  calibration_draws: 0  # re-resamplings with calibrations drawn from the covariance
  seed: 1
encode:
  budget: auto          # auto, lossless, relative_rms, rms, bytes, count (+ budget_value)
  auto_total_increase: 0.05   # auto: compression adds at most 5 % to the total error
  quantization: auto    # none, auto, bits (+ quantization_bits), step (+ quantization_step)
  colour: joint         # separate, joint, opponent, joint-opponent
  zstd_level: 9
export:                 # the luminaire's far-field tables beside the .wlf (docs/photometry.md)
  ies: true             # IES LM-63 (ies_version: 2019 or 2002)
  ldt: true             # EULUMDAT
  angles: [5, 2.5]      # C-plane and gamma steps, degrees
  symmetry: auto        # auto (from the data), none, bilateral, quadrilateral, rotational
  tm25: false           # TM-25-13 ray file P.ray (off: 10^6 rays are 28 MB beside a .wlf of tens of kB)
  tm25_rays: 1000000    # rays in it, 1 to 10^9
report:
  error_budget: true    # with truth/: measure every part against the true light field
  rate_distortion: [0.01, 0.05, 0.2]
  held_out_positions: 1
  view_size_px: 160
