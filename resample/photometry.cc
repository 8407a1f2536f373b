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

Photometry::Photometry(const acquisition::CaptureManifest& capture, const acquisition::CameraIntrinsics& camera)
    : capture_(&capture), camera_(camera), channels_(static_cast<int>(capture.channels.size())) {
  if (channels_ != 1 && channels_ != 3) {
    throw Error({.file = (capture.directory / "capture.yaml").string(), .field = "sensor.channels",
                 .rule = "resampling needs 1 (Y) or 3 (R, G, B) channels"});
  }
  const acquisition::SensorModel& s = capture.sensor;
  const bool png = capture.luminance_format == acquisition::PixelFormat::kPng16;
  quantization_dn2_ = png ? 1.0 / 12.0 : 0.0;
  const double well_dn = s.black_level_dn + s.full_well_e / s.gain_e_per_dn;
  const double clip_dn = png ? std::min(well_dn, std::ldexp(1.0, s.bit_depth) - 1.0) : well_dn;
  saturation_dn_ = clip_dn - kSaturationSigmas * std::sqrt(s.full_well_e) / s.gain_e_per_dn;
  const int w = camera.width_px, h = camera.height_px;
  radiance_s_per_dn_.resize(static_cast<size_t>(w) * h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      radiance_s_per_dn_[static_cast<size_t>(y) * w + x] =
          static_cast<float>(acquisition::DnToRadianceScale(camera, s, 1.0, x, y));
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
  const double black = capture_->sensor.black_level_dn;
  const size_t nf = frames.size();
  // The estimate the frames' variances are evaluated at: the longest
  // unsaturated exposure first (the best signal-to-noise ratio), then the
  // merged value once more.
  constexpr int kRefinements = 2;
  for (size_t px = 0; px < plane; ++px) {
    const double k = radiance_s_per_dn_[px];
    for (int c = 0; c < nc; ++c) {
      double estimate = std::numeric_limits<double>::quiet_NaN();
      for (size_t e = nf; e-- > 0;) {
        const double dn = frames[e].dn[px * nc + c];
        if (dn < saturation_dn_) {
          estimate = (dn - black) * k / exposures_s[e];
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
          const double dn = frames[e].dn[px * nc + c];
          if (dn >= saturation_dn_) continue;
          const double scale = k / exposures_s[e];  // radiance per DN
          const double var = VarianceDn2(estimate / scale) * scale * scale;
          const double wt = 1.0 / var;
          sum_w += wt;
          sum_wl += wt * (dn - black) * scale;
        }
        estimate = sum_wl / sum_w;
      }
      out.radiance[o] = static_cast<float>(estimate);
      out.variance[o] = static_cast<float>(1.0 / sum_w);
    }
  }
  return out;
}

}  // namespace nfp::resample
