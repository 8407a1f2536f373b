#include "nfp/resample/photometry.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "nfp/acquisition/sensor.h"
#include "nfp/core/error.h"
#include "nfp/io/image.h"

namespace nfp::resample {
namespace {

[[noreturn]] void Fail(const acquisition::CaptureFrame& frame, const std::string& rule, const std::string& value = "") {
  throw Error({.file = frame.path.string(), .value = value, .rule = rule});
}

void CheckSize(const acquisition::CaptureFrame& frame, int w, int h, int c, int width, int height, int channels) {
  if (w != width || h != height) {
    Fail(frame, "image is " + std::to_string(w) + "x" + std::to_string(h) + " px, the camera's " +
                    std::to_string(width) + "x" + std::to_string(height));
  }
  if (c != channels) {
    Fail(frame, "image has " + std::to_string(c) + " channels, the manifest's " + std::to_string(channels));
  }
}

}  // namespace

FrameDn ReadFrameDn(const acquisition::CaptureFrame& frame, acquisition::PixelFormat format, int png_sample_shift,
                    int width, int height, int channels) {
  if (!std::filesystem::is_regular_file(frame.path)) Fail(frame, "frame file is missing");
  FrameDn out;
  if (format == acquisition::PixelFormat::kPng16) {
    // ReadPng16 names the file for anything unreadable.
    const io::Png16 png = io::ReadPng16(frame.path);
    CheckSize(frame, png.width, png.height, png.channels, width, height, channels);
    out.width = png.width;
    out.height = png.height;
    out.channels = png.channels;
    out.dn.resize(png.samples.size());
    for (size_t i = 0; i < png.samples.size(); ++i) out.dn[i] = static_cast<float>(png.samples[i] >> png_sample_shift);
    return out;
  }
  auto in = OIIO::ImageInput::open(frame.path.string());
  if (!in) Fail(frame, "OpenImageIO cannot open it: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  CheckSize(frame, spec.width, spec.height, spec.nchannels, width, height, channels);
  out.width = spec.width;
  out.height = spec.height;
  out.channels = spec.nchannels;
  out.dn.resize(static_cast<size_t>(width) * height * channels);
  if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, out.dn.data())) {
    Fail(frame, "OpenImageIO cannot read it: " + in->geterror());
  }
  if (!in->close()) Fail(frame, "OpenImageIO cannot close it: " + in->geterror());
  for (size_t i = 0; i < out.dn.size(); ++i) {
    if (!std::isfinite(out.dn[i])) {
      const size_t px = i / static_cast<size_t>(channels);
      Fail(frame, "non-finite pixel value at (x " + std::to_string(px % width) + ", y " + std::to_string(px / width) +
                      ")",
           std::to_string(out.dn[i]));
    }
  }
  return out;
}

Photometry::Photometry(const acquisition::CaptureManifest& capture, const acquisition::CameraIntrinsics& camera,
                       const ResponseCorrections& corrections)
    : capture_(&capture),
      camera_(camera),
      channels_(static_cast<int>(capture.channels.size())),
      response_(capture, camera, corrections) {
  if (channels_ != 1 && channels_ != 3) {
    throw Error({.file = (capture.directory / "capture.yaml").string(), .field = "sensor.channels",
                 .rule = "resampling needs 1 (Y) or 3 (R, G, B) channels"});
  }
  const acquisition::SensorModel& s = capture.sensor;
  const bool png = capture.luminance_format == acquisition::PixelFormat::kPng16;
  quantization_dn2_ = png ? 1.0 / 12.0 : 0.0;
  const double well_dn = s.black_level_dn + s.full_well_e / s.gain_e_per_dn;
  // The ADC's top code clips raw DN: in linear DN it is where the response puts it.
  const double clip_dn = png ? std::min(well_dn, response_.Linearize(std::ldexp(1.0, s.bit_depth) - 1.0)) : well_dn;
  saturation_dn_ = clip_dn - kSaturationSigmas * std::sqrt(s.full_well_e) / s.gain_e_per_dn;
  const int w = camera.width_px, h = camera.height_px;
  radiance_s_per_dn_.resize(static_cast<size_t>(w) * h * channels_);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t px = static_cast<size_t>(y) * w + x;
      for (int c = 0; c < channels_; ++c) {
        radiance_s_per_dn_[px * channels_ + c] =
            response_.calibrated()
                ? static_cast<float>(s.gain_e_per_dn / (response_.responsivity() * response_.RelativeIllumination(px, c)))
                : static_cast<float>(acquisition::DnToRadianceScale(camera, s, 1.0, x, y));
      }
    }
  }
}

double Photometry::VarianceDn2(double signal_dn) const {
  const acquisition::SensorModel& s = capture_->sensor;
  const double signal_e = std::max(signal_dn, 0.0) * s.gain_e_per_dn;
  return (signal_e + s.read_noise_e * s.read_noise_e) / (s.gain_e_per_dn * s.gain_e_per_dn) + quantization_dn2_;
}

RadianceImage Photometry::ReadPosition(const acquisition::CapturePosition& position) const {
  if (position.luminance.empty()) {
    throw Error({.file = (capture_->directory / "capture.yaml").string(),
                 .field = "positions[" + std::to_string(position.index) + "].luminance",
                 .rule = "no luminance frames"});
  }
  std::vector<FrameDn> frames;
  std::vector<double> exposures;
  for (const acquisition::CaptureFrame& f : position.luminance) {
    frames.push_back(ReadFrameDn(f, capture_->luminance_format, capture_->png_sample_shift, camera_.width_px,
                                 camera_.height_px, channels_));
    exposures.push_back(f.exposure_s);
  }
  return Merge(frames, exposures);
}

RadianceImage Photometry::Merge(const std::vector<FrameDn>& frames, const std::vector<double>& exposures_s) const {
  NFP_CHECK_EQ(frames.size(), exposures_s.size());
  NFP_CHECK(!frames.empty());
  const int w = camera_.width_px, h = camera_.height_px, nc = channels_;
  for (const FrameDn& f : frames) {
    NFP_CHECK(f.width == w && f.height == h && f.channels == nc);
  }
  RadianceImage out;
  out.width = w;
  out.height = h;
  out.channels = nc;
  const size_t plane = static_cast<size_t>(w) * h;
  out.radiance.assign(plane * nc, 0.0f);
  out.variance.assign(plane * nc, 0.0f);
  const size_t nf = frames.size();
  // The estimate the frames' variances are evaluated at: the longest
  // unsaturated exposure first (the best signal-to-noise ratio), then the
  // merged value once more.
  constexpr int kRefinements = 2;
  std::vector<double> linear(nf);
  std::vector<CameraResponse::Dark> dark(nf);
  // Without a calibration: DN as read and the black level, without the calls.
  const bool calibrated = response_.calibrated();
  const CameraResponse::Dark black{capture_->sensor.black_level_dn, 0.0};
  for (size_t px = 0; px < plane; ++px) {
    for (int c = 0; c < nc; ++c) {
      const double k = radiance_s_per_dn_[px * nc + c];
      for (size_t e = 0; e < nf; ++e) {
        const double raw = frames[e].dn[px * nc + c];
        linear[e] = calibrated ? response_.Linearize(raw) : raw;
        dark[e] = calibrated ? response_.DarkAt(px, c, exposures_s[e]) : black;
      }
      double estimate = std::numeric_limits<double>::quiet_NaN();
      for (size_t e = nf; e-- > 0;) {
        if (linear[e] < saturation_dn_) {
          estimate = (linear[e] - dark[e].dn) * k / exposures_s[e];
          break;
        }
      }
      const size_t o = c * plane + px;
      if (std::isnan(estimate)) {
        out.radiance[o] = std::numeric_limits<float>::quiet_NaN();
        out.variance[o] = std::numeric_limits<float>::infinity();
        ++out.saturated_px;
        continue;
      }
      double sum_w = 0, sum_wl = 0;
      for (int it = 0; it < kRefinements; ++it) {
        sum_w = 0;
        sum_wl = 0;
        for (size_t e = 0; e < nf; ++e) {
          if (linear[e] >= saturation_dn_) continue;
          const double scale = k / exposures_s[e];  // radiance per DN
          const double var = (VarianceDn2(estimate / scale) + dark[e].variance_dn2) * scale * scale;
          const double wt = 1.0 / var;
          sum_w += wt;
          sum_wl += wt * (linear[e] - dark[e].dn) * scale;
        }
        estimate = sum_wl / sum_w;
      }
      out.radiance[o] = static_cast<float>(estimate);
      // The flat's error is common to the frames of the bracket: added once.
      out.variance[o] = static_cast<float>(1.0 / sum_w + estimate * estimate * response_.RelativeIlluminationVariance(px, c));
    }
  }
  return out;
}

LinearityCheck CheckLinearity(const acquisition::CaptureManifest& capture, const Photometry& photometry,
                              int max_positions) {
  LinearityCheck check;
  const CameraResponse& response = photometry.response();
  const int w = capture.nominal_camera.width_px, h = capture.nominal_camera.height_px, nc = photometry.channels();
  const size_t plane = static_cast<size_t>(w) * h;
  std::vector<double> sum_long(kLinearityBins, 0.0), sum_short(kLinearityBins, 0.0);
  constexpr double kLowest = 0.05, kHighest = 0.95;  // of the longer frame's range
  for (int b = 0; b < kLinearityBins; ++b) {
    check.level_fraction.push_back(kLowest + (kHighest - kLowest) * (b + 0.5) / kLinearityBins);
  }
  std::vector<size_t> chosen;
  const size_t n = capture.positions.size();
  const size_t take = std::min(n, static_cast<size_t>(std::max(max_positions, 1)));
  for (size_t k = 0; k < take; ++k) {
    const size_t i = k * n / take;  // spread over the capture
    if (capture.positions[i].luminance.size() >= 2) chosen.push_back(i);
  }
  for (size_t i : chosen) {
    const acquisition::CapturePosition& p = capture.positions[i];
    ++check.positions;
    std::vector<FrameDn> frames;
    for (const acquisition::CaptureFrame& f : p.luminance) {
      frames.push_back(ReadFrameDn(f, capture.luminance_format, capture.png_sample_shift, w, h, nc));
    }
    for (size_t e = 0; e + 1 < frames.size(); ++e) {
      const double t_short = p.luminance[e].exposure_s, t_long = p.luminance[e + 1].exposure_s;
      for (size_t px = 0; px < plane; ++px) {
        for (int c = 0; c < nc; ++c) {
          const double lin_long = response.Linearize(frames[e + 1].dn[px * nc + c]);
          if (lin_long >= photometry.saturation_dn()) continue;
          const CameraResponse::Dark d_long = response.DarkAt(px, c, t_long), d_short = response.DarkAt(px, c, t_short);
          const double s_long = lin_long - d_long.dn;
          const double s_short = response.Linearize(frames[e].dn[px * nc + c]) - d_short.dn;
          const double level = s_long / (photometry.saturation_dn() - d_long.dn);
          if (level < kLowest || level >= kHighest) continue;
          if (s_short < kLinearityMinSnr * std::sqrt(photometry.VarianceDn2(s_short) + d_short.variance_dn2)) continue;
          const int bin = std::min(kLinearityBins - 1, static_cast<int>((level - kLowest) / (kHighest - kLowest) * kLinearityBins));
          sum_long[bin] += s_long / t_long;
          sum_short[bin] += s_short / t_short;
          ++check.pixels;
        }
      }
    }
  }
  double all_long = 0, all_short = 0;
  for (int b = 0; b < kLinearityBins; ++b) {
    check.ratio.push_back(sum_short[b] > 0 ? sum_long[b] / sum_short[b] : std::numeric_limits<double>::quiet_NaN());
    all_long += sum_long[b];
    all_short += sum_short[b];
  }
  check.overall_ratio = all_short > 0 ? all_long / all_short : std::numeric_limits<double>::quiet_NaN();
  check.max_departure = all_short > 0 ? std::abs(check.overall_ratio - 1) : 0.0;
  check.linear = check.max_departure <= kLinearityTolerance;
  return check;
}

}  // namespace nfp::resample
