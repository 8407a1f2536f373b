// Photometry of luminance frames: a gantry position's lamp-on frames (one
// exposure, or a bracket) turned into per-pixel radiance with a noise
// variance, through the capture's sensor model (acquisition/sensor.h).
//
// Per frame and pixel, DN = sample >> png_sample_shift (16-bit PNG) or the
// float DN of an EXR frame; the radiance is (DN - black_level_dn) times
// acquisition::DnToRadianceScale (gain, responsivity, exposure, vignetting of
// the calibrated lens). A capture with a photometric section goes through
// its CameraResponse instead (camera_response.h): DN linearised, the dark
// subtracted, divided by the flat, scaled by the measured responsivity; the
// dark's and the flat's uncertainties join each pixel's variance. Frames of a bracket are merged per pixel by inverse-
// variance weights: a frame whose DN is at or near the top of its range
// (within kSaturationSigmas shot-noise sigmas of the clip level) gets no
// weight; dark frames get the small weight their read noise and quantization
// leave them. The noise variance of one frame is the sensor model's, at the
// merged radiance (not at the frame's own noisy value, which would weight
// downward fluctuations up and bias the merge):
//   var_DN = (max(signal_e, 0) + read_noise_e^2) / gain^2 + q,
// q = 1/12 for quantized PNG frames and 0 for float EXR frames.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "nfp/acquisition/camera.h"
#include "nfp/acquisition/capture_manifest.h"
#include "nfp/resample/camera_response.h"

namespace nfp::resample {

// A pixel whose DN lies within this many shot-noise sigmas (at full scale) of
// the clip level is treated as saturated: its noise is no longer Gaussian
// about the mean (the clip cuts the tail) and its mean is biased low.
inline constexpr double kSaturationSigmas = 3.0;

// One frame as DN, interleaved channels, rows top to bottom.
struct FrameDn {
  int width = 0, height = 0, channels = 0;
  std::vector<float> dn;
};

// Reads `frame` (format `format`) and checks it: the size must be
// `width` x `height` with `channels` channels, every value finite. PNG
// samples are shifted down by `png_sample_shift`. Throws nfp::Error naming
// the file for a missing or unreadable file, a wrong size or channel count,
// or a NaN / Inf value (naming the pixel).
FrameDn ReadFrameDn(const acquisition::CaptureFrame& frame, acquisition::PixelFormat format,
                    int png_sample_shift, int width, int height, int channels);

// Radiance and noise variance of every pixel of one position, planar by
// channel, rows top to bottom. Units: radiance in the unit the sensor's
// responsivity is per (cd/m^2 for Y), variance in its square. A pixel with no
// usable exposure (saturated in every frame of the bracket) has NaN radiance
// and infinite variance: Valid() is false there.
struct RadianceImage {
  int width = 0, height = 0, channels = 0;
  std::vector<float> radiance;
  std::vector<float> variance;
  int64_t saturated_px = 0;  // pixel-channels with no usable exposure

  // A window of the frame (depth-aware resampling keeps only the part of
  // each frame its lookups can reach, internal::CropToWindow): frame pixel
  // (x, y) is stored at (x - x0, y - y0) of this width x height, and the
  // whole frame is frame_width x frame_height (0: the image is the frame).
  int x0 = 0, y0 = 0, frame_width = 0, frame_height = 0;

  size_t Offset(int c, int x, int y) const {
    return (static_cast<size_t>(c) * height + y) * width + x;
  }
  bool Valid(int c, int x, int y) const { return !std::isnan(radiance[Offset(c, x, y)]); }
  int FrameWidth() const { return frame_width > 0 ? frame_width : width; }
  int FrameHeight() const { return frame_height > 0 ? frame_height : height; }
  // The offset of frame pixel (x, y), which must lie in the window.
  size_t FrameOffset(int c, int x, int y) const { return Offset(c, x - x0, y - y0); }
  // Whether frame pixels (x, y) and (x + 1, y + 1) lie in the window, as a
  // bilinear lookup needs (one beyond it would be a wrong window, not bad input).
  bool WindowHolds(int x, int y) const { return x >= x0 && y >= y0 && x + 1 - x0 < width && y + 1 - y0 < height; }
};

// The photometric model of one capture under one calibrated lens: the
// per-pixel radiance scale is computed once and reused for every position.
class Photometry {
 public:
  // Throws nfp::Error if the lens's vignetting is not positive somewhere
  // (acquisition::Vignetting) or the manifest's channels are not 1 or 3.
  Photometry(const acquisition::CaptureManifest& capture, const acquisition::CameraIntrinsics& camera,
             const ResponseCorrections& corrections = {});

  // Reads and merges `position`'s luminance frames (see the header comment).
  // Throws as ReadFrameDn, and nfp::Error if the position has no frames.
  RadianceImage ReadPosition(const acquisition::CapturePosition& position) const;

  // Merges frames already read (one per entry of `exposures_s`, ascending).
  RadianceImage Merge(const std::vector<FrameDn>& frames, const std::vector<double>& exposures_s) const;

  // Noise variance of one frame's DN for a mean signal of `signal_dn` above black.
  double VarianceDn2(double signal_dn) const;
  // DN at and above which a frame's pixel counts as saturated.
  double saturation_dn() const { return saturation_dn_; }
  int channels() const { return channels_; }
  const CameraResponse& response() const { return response_; }

 private:
  const acquisition::CaptureManifest* capture_;
  acquisition::CameraIntrinsics camera_;
  int channels_ = 1;
  double quantization_dn2_ = 0;
  double saturation_dn_ = 0;  // linear DN
  CameraResponse response_;
  // Radiance times seconds per DN above dark, per pixel (row-major) and
  // channel: DnToRadianceScale(...) * exposure_s without a calibration.
  std::vector<float> radiance_s_per_dn_;
};
// The bracket's linearity, from frames already corrected by the
// Photometry's CameraResponse (so with a response curve it checks the
// curve): for each pair of consecutive exposures of a position, the pixels
// the longer frame holds in [5, 95] % of its range (to saturation) and the
// shorter one above kLinearityMinSnr sigmas; the ratio of the sums of their
// rates (signal / exposure), longer over shorter. A linear camera with true
// exposure times gives 1; a compressive response less (the longer frame is
// higher up the curve); `max_departure` is |ratio - 1|. The same ratio per
// level bin (kLinearityBins over [5, 95] %, by the longer frame's level) is
// for the report: it shows where the curve bends, but selecting pixels by a
// noisy level biases each bin by a fraction of the noise, so the verdict
// uses the overall ratio.
inline constexpr int kLinearityBins = 4;
inline constexpr double kLinearityMinSnr = 20;
// Above this the report calls the response non-linear (or the exposure
// times wrong): a 0.4 % rate error between the frames of a bracket, which
// a merged value can inherit in full. A linear simulated camera measures
// 7e-5, one with nonlinearity 0.1 measures 0.029 uncorrected and 7e-5
// through its curve (the Linearity tests).
inline constexpr double kLinearityTolerance = 0.004;
struct LinearityCheck {
  int positions = 0;       // positions with a bracket of two or more frames
  int64_t pixels = 0;      // pixel pairs compared
  std::vector<double> level_fraction;  // each bin's centre, fraction of the longer frame's range
  std::vector<double> ratio;           // per bin (NaN: empty)
  double overall_ratio = 1;            // NaN: nothing compared
  double max_departure = 0;
  bool linear = true;      // max_departure <= kLinearityTolerance (true when nothing to compare)
};
// Reads up to `max_positions` positions spread over the capture.
LinearityCheck CheckLinearity(const acquisition::CaptureManifest& capture, const Photometry& photometry,
                              int max_positions = 8);



}  // namespace nfp::resample
