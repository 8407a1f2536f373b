// The part of each frame depth-aware resampling can look at (internal.h
// ApertureWindows, CropToWindow): with the patch an aperture, every lookup
// is where a camera sees a point through the patch, so the frames need only
// the patch's image and the sweep window's reach around it.
#include <algorithm>
#include <cmath>

#include "nfp/core/error.h"
#include "resample/internal.h"

namespace nfp::resample::internal {
namespace {

// Points per edge of the dilated patch whose images bound the window: the
// projection is smooth, and the margin below covers what bends between them.
constexpr int kEdgeSamples = 64;
// Pixels beyond the projected outline: the bilinear footprint (1), the
// outline's bending between samples and rounding, with room to spare.
constexpr int kMarginPx = 3;

}  // namespace

std::vector<PixelWindow> ApertureWindows(const std::vector<std::vector<CameraView>>& views,
                                         const std::vector<const acquisition::CameraIntrinsics*>& lenses,
                                         const Patch& patch, double reach_m) {
  NFP_CHECK(!views.empty() && views.size() == lenses.size());
  const size_t n = views.front().size();
  std::vector<PixelWindow> out(n);
  std::vector<bool> whole(n, false);
  std::vector<bool> started(n, false);
  // The patch dilated by reach_m in its plane: the sweep's window taps
  // reach that far beyond the points seen through the patch.
  const double du = reach_m / patch.width_m, dv = reach_m / patch.height_m;
  for (size_t k = 0; k < views.size(); ++k) {
    NFP_CHECK(views[k].size() == n);
    const acquisition::CameraIntrinsics& lens = *lenses[k];
    const Visibility visibility(lens, patch);
    for (size_t i = 0; i < n; ++i) {
      for (int e = 0; e < 4 * kEdgeSamples && !whole[i]; ++e) {
        const double t = double(e % kEdgeSamples) / kEdgeSamples;
        const int side = e / kEdgeSamples;
        const double u = side == 0 ? t : side == 1 ? 1.0 : side == 2 ? 1.0 - t : 0.0;
        const double v = side == 0 ? 0.0 : side == 1 ? t : side == 2 ? 1.0 : 1.0 - t;
        Eigen::Vector2d px;
        // A point behind the camera or beyond its field: the outline does
        // not bound the image; keep the whole frame.
        if (!visibility.Project(views[k][i], patch.PointAt(-du + u * (1 + 2 * du), -dv + v * (1 + 2 * dv)), &px)) {
          whole[i] = true;
          break;
        }
        PixelWindow& w = out[i];
        const int x = static_cast<int>(std::floor(px.x())), y = static_cast<int>(std::floor(px.y()));
        if (!started[i]) {
          w = {x, y, x + 1, y + 1};
          started[i] = true;
        }
        w.x0 = std::min(w.x0, x);
        w.y0 = std::min(w.y0, y);
        w.x1 = std::max(w.x1, x + 1);
        w.y1 = std::max(w.y1, y + 1);
      }
    }
  }
  const int width = lenses.front()->width_px, height = lenses.front()->height_px;
  for (size_t i = 0; i < n; ++i) {
    PixelWindow& w = out[i];
    if (whole[i]) {
      w = {0, 0, width, height};
      continue;
    }
    w.x0 = std::clamp(w.x0 - kMarginPx, 0, width);
    w.y0 = std::clamp(w.y0 - kMarginPx, 0, height);
    w.x1 = std::clamp(w.x1 + kMarginPx + 1, w.x0, width);
    w.y1 = std::clamp(w.y1 + kMarginPx + 1, w.y0, height);
    // Bilinear lookups clamp to the frame's last two rows and columns.
    if (w.x1 - w.x0 < 2 || w.y1 - w.y0 < 2) w = {0, 0, std::min(2, width), std::min(2, height)};
  }
  return out;
}

RadianceImage CropToWindow(const RadianceImage& image, const PixelWindow& w) {
  NFP_CHECK(image.frame_width == 0 && w.x0 >= 0 && w.y0 >= 0 && w.x1 <= image.width && w.y1 <= image.height);
  if (w.x0 == 0 && w.y0 == 0 && w.x1 == image.width && w.y1 == image.height) return image;
  RadianceImage out;
  out.width = w.x1 - w.x0;
  out.height = w.y1 - w.y0;
  out.channels = image.channels;
  out.saturated_px = image.saturated_px;
  out.x0 = w.x0;
  out.y0 = w.y0;
  out.frame_width = image.width;
  out.frame_height = image.height;
  const size_t plane = static_cast<size_t>(out.width) * out.height;
  out.radiance.resize(plane * out.channels);
  out.variance.resize(plane * out.channels);
  for (int c = 0; c < image.channels; ++c) {
    for (int y = 0; y < out.height; ++y) {
      const size_t from = image.Offset(c, w.x0, w.y0 + y), to = out.Offset(c, 0, y);
      std::copy_n(image.radiance.begin() + static_cast<std::ptrdiff_t>(from), out.width,
                  out.radiance.begin() + static_cast<std::ptrdiff_t>(to));
      std::copy_n(image.variance.begin() + static_cast<std::ptrdiff_t>(from), out.width,
                  out.variance.begin() + static_cast<std::ptrdiff_t>(to));
    }
  }
  return out;
}

}  // namespace nfp::resample::internal
