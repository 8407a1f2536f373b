# nfp process preset "balanced": the default trade of time for error.
# Every key is documented in docs/pipeline.md; unknown keys are errors.
format_version: 1
name: balanced
grid: {u: 16, v: 16, kappa: 32, lambda: 32}   # per axis, powers of two
# patches: [opening]                          # default: every patch in capture.yaml
calibrate:
  lens: auto            # none, k1, k1k2, k1k2p, k1k2pk3, rational, thin_prism, or auto (the ladder)
  rig: auto             # free_poses, parametric_gantry, or auto
  holdout_folds: 5
  robust_loss_scale_px: 1.0
  min_corners: 12
  refine_corners: true
resample:
  method: depth         # nearest, interpolate, splat, depth (docs/resample.md)
  subsamples: 2         # stratified sub-samples per cell and axis
  spatial_subsamples: 4 # spatial ones, if more (0: as subsamples); 4: the cells' 3.75 cm averaged over 4 x 4 points (docs/accuracy.md, "depth, 4^2 spatial": about twice the time)
  depth_max_m: 0        # depth: the sweep's range behind the patch (0: from the images)
  depth_aperture: true  # depth: the patch is the luminaire's opening (false: an open source above it)
  calibration_draws: 4  # re-resamplings with calibrations drawn from the covariance
  seed: 1
encode:
  budget: auto          # auto, lossless, relative_rms, rms, bytes, count (+ budget_value)
  auto_total_increase: 0.05   # auto: compression adds at most 5 % to the total error
  quantization: auto    # none, auto, bits (+ quantization_bits), step (+ quantization_step)
  colour: joint         # separate, joint, opponent, joint-opponent
  zstd_level: 19
export:                 # the luminaire's far-field tables beside the .wlf (docs/photometry.md)
  ies: true             # IES LM-63 (ies_version: 2019 or 2002)
  ldt: true             # EULUMDAT
  angles: [5, 2.5]      # C-plane and gamma steps, degrees
  symmetry: auto        # auto (from the data), none, bilateral, quadrilateral, rotational
  tm25: false           # TM-25-13 ray file P.ray (off: 10^6 rays are 28 MB beside a .wlf of tens of kB)
  tm25_rays: 1000000    # rays in it, 1 to 10^9
report:
  error_budget: true    # with truth/: measure every part against the true light field
  rate_distortion: [0.005, 0.01, 0.02, 0.05, 0.1, 0.2]
  held_out_positions: 3
  view_size_px: 160
