#include "nfp/resample/camera_response.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "nfp/acquisition/sensor.h"
#include "nfp/core/error.h"
#include "nfp/resample/photometry.h"

namespace nfp::resample {
namespace {

// Two exposures closer than this (relative) are the same setting: a log
// written with fewer digits than the manifest still matches its darks.
constexpr double kSameExposureRel = 1e-6;

bool SameExposure(double a, double b) { return std::abs(a - b) <= kSameExposureRel * std::max(a, b); }

std::string ManifestFile(const acquisition::CaptureManifest& c) { return (c.directory / "capture.yaml").string(); }

}  // namespace

CameraResponse::CameraResponse(const acquisition::CaptureManifest& capture, const acquisition::CameraIntrinsics& camera,
                               const ResponseCorrections& corrections)
    : capture_(&capture),
      channels_(static_cast<int>(capture.channels.size())),
      width_(camera.width_px),
      height_(camera.height_px),
      pixels_(static_cast<size_t>(camera.width_px) * camera.height_px) {
  const acquisition::SensorModel& s = capture.sensor;
  const acquisition::PhotometricCalibrationFrames& ph = capture.photometric;
  const int w = camera.width_px, h = camera.height_px;
  quantization_dn2_ = capture.luminance_format == acquisition::PixelFormat::kPng16 ? 1.0 / 12.0 : 0.0;
  summary_.stated_responsivity = s.responsivity;
  summary_.responsivity = s.responsivity;

  // 1. The response curve.
  if (corrections.response && ph.response) {
    raw_dn_ = ph.response->raw_dn;
    linear_dn_ = ph.response->linear_dn;
    summary_.response_curve = true;
    calibrated_ = true;
  }

  // 2. Darks: grouped by exposure, averaged; a line through the groups.
  summary_.dark_source = "black_level_dn";
  if (corrections.darks && !ph.darks.empty()) {
    std::vector<acquisition::CaptureFrame> darks = ph.darks;
    std::stable_sort(darks.begin(), darks.end(), [](const auto& a, const auto& b) { return a.exposure_s < b.exposure_s; });
    for (const acquisition::CaptureFrame& f : darks) {
      if (dark_groups_.empty() || !SameExposure(dark_groups_.back().exposure_s, f.exposure_s)) {
        dark_groups_.push_back({f.exposure_s, 0, std::vector<float>(pixels_ * channels_, 0.0f)});
      }
      DarkGroup& g = dark_groups_.back();
      const std::vector<float> dn = LinearFrame(f);
      // A running mean keeps float precision for any number of frames.
      ++g.frames;
      for (size_t i = 0; i < dn.size(); ++i) g.mean_dn[i] += (dn[i] - g.mean_dn[i]) / static_cast<float>(g.frames);
    }
    dark_frames_ = static_cast<int>(darks.size());
    summary_.dark_frames = dark_frames_;
    for (const DarkGroup& g : dark_groups_) summary_.dark_exposures_s.push_back(g.exposure_s);
    summary_.dark_source = dark_groups_.size() >= 2 ? "dark frames (per exposure; offset + rate model between)"
                                                    : "dark frames (one exposure)";
    if (dark_groups_.size() >= 2) {
      double n = 0;
      for (const DarkGroup& g : dark_groups_) {
        n += g.frames;
        dark_t_mean_s_ += g.frames * g.exposure_s;
      }
      dark_t_mean_s_ /= n;
      for (const DarkGroup& g : dark_groups_) {
        dark_t_spread_s2_ += g.frames * (g.exposure_s - dark_t_mean_s_) * (g.exposure_s - dark_t_mean_s_);
      }
      dark_offset_dn_.resize(pixels_ * channels_);
      dark_rate_dn_per_s_.resize(pixels_ * channels_);
      for (size_t i = 0; i < pixels_ * channels_; ++i) {
        double mean = 0, cov = 0;
        for (const DarkGroup& g : dark_groups_) mean += g.frames * double(g.mean_dn[i]);
        mean /= n;
        for (const DarkGroup& g : dark_groups_) cov += g.frames * (g.exposure_s - dark_t_mean_s_) * (g.mean_dn[i] - mean);
        const double rate = cov / dark_t_spread_s2_;
        dark_rate_dn_per_s_[i] = static_cast<float>(rate);
        dark_offset_dn_[i] = static_cast<float>(mean - rate * dark_t_mean_s_);
      }
    }
    // Every exposure the capture uses must have a dark.
    auto need = [&](double t, const std::string& what) {
      bool ok = dark_groups_.size() >= 2;
      for (const DarkGroup& g : dark_groups_) ok = ok || SameExposure(g.exposure_s, t);
      if (!ok) {
        throw Error({.file = ManifestFile(capture), .field = "photometric.darks", .value = std::to_string(t) + " s",
                     .rule = "no dark frame of the exposure of " + what +
                             ", and darks of one exposure cannot model dark current (give darks of that exposure, "
                             "or of two or more exposures)"});
      }
    };
    for (const acquisition::CapturePosition& p : capture.positions) {
      for (const acquisition::CaptureFrame& f : p.luminance) need(f.exposure_s, f.file);
    }
    if (ph.flat) need(ph.flat->frame.exposure_s, ph.flat->frame.file);
    if (ph.reference) need(ph.reference->frame.exposure_s, ph.reference->frame.file);
    calibrated_ = true;
  }

  // 3. The flat (or the model's vignetting).
  illumination_.resize(pixels_ * channels_);
  std::vector<double> model(pixels_);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) model[static_cast<size_t>(y) * w + x] = acquisition::Vignetting(camera, s, x, y);
  }
  summary_.flat_source = "sensor model";
  double normalisation_var_rel = 0;
  if (corrections.flat && ph.flat) {
    const acquisition::CaptureFrame& f = ph.flat->frame;
    const std::vector<float> dn = LinearFrame(f);
    illumination_variance_.resize(pixels_ * channels_);
    const int half = std::max(2, static_cast<int>(std::lround(kFlatNormalisationHalfSide * 0.5 * std::hypot(w, h))));
    const int cx = std::clamp(static_cast<int>(std::lround(camera.cx)), half, w - 1 - half);
    const int cy = std::clamp(static_cast<int>(std::lround(camera.cy)), half, h - 1 - half);
    double sum_var_rel = 0, sum_dep2 = 0;
    for (int c = 0; c < channels_; ++c) {
      std::vector<double> signal(pixels_), var(pixels_);
      for (size_t px = 0; px < pixels_; ++px) {
        const Dark d = DarkAt(px, c, f.exposure_s);
        signal[px] = dn[Index(px, c)] - d.dn;
        var[px] = FrameVarianceDn2(signal[px]) / ph.flat->frames_averaged + d.variance_dn2;
        if (!(signal[px] > 0)) {
          throw Error({.file = f.path.string(), .field = "photometric.flat",
                       .value = std::to_string(signal[px]) + " DN",
                       .rule = "the flat's signal above dark must be positive at every pixel; it is not at (x " +
                               std::to_string(px % w) + ", y " + std::to_string(px / w) + ")"});
        }
      }
      double norm = 0, norm_var = 0;
      int n = 0;
      for (int y = cy - half; y <= cy + half; ++y) {
        for (int x = cx - half; x <= cx + half; ++x) {
          norm += signal[static_cast<size_t>(y) * w + x];
          norm_var += var[static_cast<size_t>(y) * w + x];
          ++n;
        }
      }
      norm /= n;
      normalisation_var_rel = std::max(normalisation_var_rel, norm_var / (double(n) * n) / (norm * norm));
      for (size_t px = 0; px < pixels_; ++px) {
        illumination_[Index(px, c)] = static_cast<float>(signal[px] / norm);
        const double var_rel = var[px] / (signal[px] * signal[px]);
        illumination_variance_[Index(px, c)] = static_cast<float>(var_rel);
        sum_var_rel += var_rel;
        const double dep = signal[px] / norm / model[px] - 1;
        sum_dep2 += dep * dep;
      }
    }
    summary_.flat_source = "flat frame";
    summary_.flat_rms_uncertainty_rel = std::sqrt(sum_var_rel / double(pixels_ * channels_));
    summary_.flat_rms_departure_rel = std::sqrt(sum_dep2 / double(pixels_ * channels_));
    calibrated_ = true;
  } else {
    for (size_t px = 0; px < pixels_; ++px) {
      for (int c = 0; c < channels_; ++c) illumination_[Index(px, c)] = static_cast<float>(model[px]);
    }
  }

  // 4. The absolute scale.
  summary_.scale_source = "stated responsivity";
  summary_.responsivity_uncertainty_rel = std::sqrt(ph.responsivity_uncertainty_rel * ph.responsivity_uncertainty_rel +
                                                    normalisation_var_rel);
  if (corrections.reference && ph.reference) {
    const acquisition::LuminanceReference& r = *ph.reference;
    const std::vector<float> dn = LinearFrame(r.frame);
    double sum = 0, sum_var = 0;
    int64_t n = 0;
    for (int c = 0; c < channels_; ++c) {
      for (int y = r.y_px; y < r.y_px + r.height_px; ++y) {
        for (int x = r.x_px; x < r.x_px + r.width_px; ++x) {
          const size_t px = static_cast<size_t>(y) * w + x;
          const Dark d = DarkAt(px, c, r.frame.exposure_s);
          const double signal = dn[Index(px, c)] - d.dn;
          const double per = 1.0 / (r.frame.exposure_s * illumination_[Index(px, c)]);
          const double rate = signal * per;  // DN per second at relative illumination 1
          sum += rate;
          sum_var += (FrameVarianceDn2(signal) + d.variance_dn2) * per * per +
                     rate * rate * RelativeIlluminationVariance(px, c);
          ++n;
        }
      }
    }
    const double mean = sum / double(n);
    if (!(mean > 0)) {
      throw Error({.file = r.frame.path.string(), .field = "photometric.reference.region_px",
                   .value = std::to_string(mean) + " DN/s",
                   .rule = "the reference's mean signal above dark must be positive (is the region on the patch?)"});
    }
    summary_.scale_source = "luminance reference";
    summary_.responsivity = mean * s.gain_e_per_dn / r.luminance_cd_m2;
    summary_.reference_statistical_rel = std::sqrt(sum_var) / double(n) / mean;
    summary_.responsivity_uncertainty_rel =
        std::hypot(r.uncertainty_rel, summary_.reference_statistical_rel);
    calibrated_ = true;
  }

  // What the darks amount to at the longest luminance exposure.
  double longest = 0;
  for (const acquisition::CapturePosition& p : capture.positions) {
    for (const acquisition::CaptureFrame& f : p.luminance) longest = std::max(longest, f.exposure_s);
  }
  if (!dark_groups_.empty() && longest > 0) {
    double sum_var = 0, sum_above = 0;
    for (size_t px = 0; px < pixels_; ++px) {
      for (int c = 0; c < channels_; ++c) {
        const Dark d = DarkAt(px, c, longest);
        sum_var += d.variance_dn2;
        sum_above += d.dn - s.black_level_dn;
      }
    }
    summary_.dark_rms_uncertainty_dn = std::sqrt(sum_var / double(pixels_ * channels_));
    summary_.dark_mean_above_black_dn = sum_above / double(pixels_ * channels_);
  }
}

double CameraResponse::FrameVarianceDn2(double signal_dn) const {
  const acquisition::SensorModel& s = capture_->sensor;
  const double signal_e = std::max(signal_dn, 0.0) * s.gain_e_per_dn;
  return (signal_e + s.read_noise_e * s.read_noise_e) / (s.gain_e_per_dn * s.gain_e_per_dn) + quantization_dn2_;
}

double CameraResponse::Linearize(double raw) const {
  if (raw_dn_.empty()) return raw;
  // The segment raw falls in, or the end segment beyond either end.
  const size_t hi = std::clamp<size_t>(std::upper_bound(raw_dn_.begin(), raw_dn_.end(), raw) - raw_dn_.begin(), 1,
                                       raw_dn_.size() - 1);
  const size_t lo = hi - 1;
  const double t = (raw - raw_dn_[lo]) / (raw_dn_[hi] - raw_dn_[lo]);
  return linear_dn_[lo] + t * (linear_dn_[hi] - linear_dn_[lo]);
}

CameraResponse::Dark CameraResponse::DarkAt(size_t pixel, int c, double exposure_s) const {
  const acquisition::SensorModel& s = capture_->sensor;
  if (dark_groups_.empty()) return {s.black_level_dn, 0.0};
  const size_t i = Index(pixel, c);
  for (const DarkGroup& g : dark_groups_) {
    if (SameExposure(g.exposure_s, exposure_s)) {
      const double dn = g.mean_dn[i];
      return {dn, FrameVarianceDn2(dn - s.black_level_dn) / g.frames};
    }
  }
  // The constructor checked that the line exists for every exposure used.
  NFP_CHECK(!dark_offset_dn_.empty());
  const double dn = dark_offset_dn_[i] + dark_rate_dn_per_s_[i] * exposure_s;
  const double dt = exposure_s - dark_t_mean_s_;
  return {dn, FrameVarianceDn2(dn - s.black_level_dn) * (1.0 / dark_frames_ + dt * dt / dark_t_spread_s2_)};
}

std::vector<float> CameraResponse::LinearFrame(const acquisition::CaptureFrame& frame) const {
  FrameDn f = ReadFrameDn(frame, capture_->luminance_format, capture_->png_sample_shift, width_, height_, channels_);
  if (!raw_dn_.empty()) {
    for (float& v : f.dn) v = static_cast<float>(Linearize(v));
  }
  return std::move(f.dn);
}

}  // namespace nfp::resample
