// The camera's photometric calibration from a capture's `photometric`
// section (docs/capture-format.md, acquisition/capture_manifest.h): what
// Photometry applies to every luminance frame, in this order:
//   1. linearise:   linear = response(raw DN), piecewise linear through the
//                   stated curve, extended by its end segments (identity
//                   without a curve);
//   2. dark:        subtract the dark level of that pixel and exposure: the
//                   mean of the dark frames of exactly that exposure; else,
//                   with darks of two or more exposures, the per-pixel
//                   straight line offset + rate x exposure fitted to them
//                   (least squares, each exposure weighted by its frames);
//                   without darks, the sensor's black_level_dn;
//   3. flat:        divide by the relative illumination: the flat frame
//                   (linearised, dark-subtracted) over its mean in a square
//                   of kFlatNormalisationHalfSide_px around the principal
//                   point, where the stated responsivity holds; without a
//                   flat, the sensor model's vignetting;
//   4. scale:       gain / (responsivity x exposure): the responsivity
//                   measured on the luminance reference (its pixels through
//                   1-3, against its stated luminance) or the stated one.
// Each step's uncertainty is kept: the dark's and the flat's per pixel
// (they join the image noise there, independent from pixel to pixel), the
// scale's as one relative number for the whole capture (it moves every
// value, flux and intensity alike, together).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "nfp/acquisition/camera.h"
#include "nfp/acquisition/capture_manifest.h"

namespace nfp::resample {

// The flat's normalisation square: (2 h + 1)^2 pixels around the principal
// point, h = this fraction of the half diagonal (at least 2 px): small
// enough that the natural vignetting varies by under 0.01 % across it on
// the shipped rigs, large enough to average the flat's noise down.
inline constexpr double kFlatNormalisationHalfSide = 0.02;

// Which steps to apply (all by default). A step switched off falls back to
// the sensor model (black level, model vignetting, stated responsivity, no
// linearisation), which is how a test measures what a defect costs.
struct ResponseCorrections {
  bool darks = true;
  bool flat = true;
  bool response = true;
  bool reference = true;
};

// What the report says about each step.
struct CameraResponseSummary {
  std::string dark_source;         // "dark frames (per exposure)", "dark frames (offset + rate model)", "black_level_dn"
  int dark_frames = 0;
  std::vector<double> dark_exposures_s;
  double dark_rms_uncertainty_dn = 0;     // RMS over pixels of the dark level's standard uncertainty, at the longest luminance exposure
  double dark_mean_above_black_dn = 0;    // mean dark level less black_level_dn, same exposure: what ignoring it costs
  std::string flat_source;         // "flat frame", "sensor model"
  double flat_rms_uncertainty_rel = 0;    // RMS over pixels of the flat's relative standard uncertainty
  double flat_rms_departure_rel = 0;      // RMS over pixels of flat / model vignetting - 1: what the model would miss
  bool response_curve = false;
  std::string scale_source;        // "luminance reference", "stated responsivity"
  double stated_responsivity = 0;
  double responsivity = 0;         // used
  double responsivity_uncertainty_rel = 0;  // the absolute scale's standard uncertainty (0: not stated)
  double reference_statistical_rel = 0;     // of which the reference frame's noise
};

class CameraResponse {
 public:
  // Reads the photometric section's frames (as ReadFrameDn: sizes, channels,
  // finite values) for `camera` (the calibrated lens: the principal point the
  // flat is normalised at, and the model vignetting). Throws nfp::Error
  // naming the file for a bad frame, a flat that is not positive somewhere
  // (naming the pixel), an exposure no dark can serve, a reference whose
  // signal is not positive.
  CameraResponse(const acquisition::CaptureManifest& capture, const acquisition::CameraIntrinsics& camera,
                 const ResponseCorrections& corrections = {});

  double Linearize(double raw_dn) const;
  // Dark level (linear DN) of pixel `pixel` (row-major), channel `c`, for an
  // exposure of `exposure_s`, and its variance (DN^2).
  struct Dark {
    double dn = 0;
    double variance_dn2 = 0;
  };
  Dark DarkAt(size_t pixel, int c, double exposure_s) const;
  // Relative illumination (1 on axis) and its relative variance.
  double RelativeIllumination(size_t pixel, int c) const { return illumination_[Index(pixel, c)]; }
  double RelativeIlluminationVariance(size_t pixel, int c) const {
    return illumination_variance_.empty() ? 0.0 : illumination_variance_[Index(pixel, c)];
  }
  double responsivity() const { return summary_.responsivity; }
  const CameraResponseSummary& summary() const { return summary_; }
  // Whether any step differs from the sensor model (a version 1 capture: none).
  bool calibrated() const { return calibrated_; }

 private:
  size_t Index(size_t pixel, int c) const { return pixel * channels_ + c; }
  // The single-frame DN variance for a signal of `signal_dn` above black (the sensor model).
  double FrameVarianceDn2(double signal_dn) const;
  std::vector<float> LinearFrame(const acquisition::CaptureFrame& frame) const;

  const acquisition::CaptureManifest* capture_;
  int channels_ = 1;
  int width_ = 0, height_ = 0;
  size_t pixels_ = 0;
  double quantization_dn2_ = 0;
  bool calibrated_ = false;
  std::vector<double> raw_dn_, linear_dn_;  // the response curve, if used
  // Darks: per distinct exposure, the mean linear DN per pixel-channel and frame count.
  struct DarkGroup {
    double exposure_s = 0;
    int frames = 0;
    std::vector<float> mean_dn;
  };
  std::vector<DarkGroup> dark_groups_;
  // The straight-line model (two or more exposures): per pixel-channel.
  std::vector<float> dark_offset_dn_, dark_rate_dn_per_s_;
  double dark_t_mean_s_ = 0, dark_t_spread_s2_ = 0;  // weighted mean exposure, sum N_k (t_k - mean)^2
  int dark_frames_ = 0;
  std::vector<float> illumination_, illumination_variance_;
  CameraResponseSummary summary_;
};

}  // namespace nfp::resample
