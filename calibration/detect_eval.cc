// nfp_detect_eval CAPTURE_DIR [--threads N]: board detection on a simulated
// capture against its truth (corner RMS, bias and worst error, with and
// without the sub-pixel refinement), the reasons views were rejected, and the
// median detection time per image (one thread). An evaluation tool: it reads
// truth/, which calibration never does. NFP_DUMP=IMAGE prints that view's
// corner errors.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <map>
#include <string>

#include "detect_truth.h"
#include "nfp/calibration/detect.h"
#include "nfp/core/error.h"

namespace {

using namespace nfp;
using namespace nfp::calibration;

void Report(const char* label, const acquisition::CaptureManifest& capture, const detect_truth::DetectTruth& truth,
            const std::vector<ViewObservations>& views) {
  for (ViewKind kind : {ViewKind::kIntrinsics, ViewKind::kPosition}) {
    int n = 0, usable = 0;
    for (const auto& v : views) {
      if (v.kind == kind) ++n, usable += v.usable;
    }
    const auto e = detect_truth::CornerErrors(capture, truth, views, kind, true);
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    double worst = 0;
    for (const auto& x : e) mean += x / static_cast<double>(e.size()), worst = std::max(worst, x.norm());
    std::printf("%-10s %-10s views %3d usable %3d corners %5zu  rms %.4f px  mean (%+.4f, %+.4f)  max %.3f px\n", label,
                kind == ViewKind::kIntrinsics ? "intrinsics" : "positions", n, usable, e.size(),
                detect_truth::Rms(e), mean.x(), mean.y(), worst);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s CAPTURE_DIR [--threads N]\n", argv[0]);
    return 2;
  }
  int threads = 0;
  for (int i = 2; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--threads") == 0) threads = std::atoi(argv[i + 1]);
  }
  try {
    const auto capture = acquisition::ReadCaptureManifest(argv[1]);
    const auto truth = detect_truth::DetectTruth::Load(capture);
    DetectOptions options;
    options.threads = threads;
    const auto refined = DetectCapture(capture, options);
    Report("masked", capture, truth, refined);
    options.masked_refinement = false;
    Report("subpix", capture, truth, DetectCapture(capture, options));
    options.masked_refinement = true;
    options.refine_corners = false;
    Report("unrefined", capture, truth, DetectCapture(capture, options));
    std::map<std::string, int> reasons;
    for (const auto& v : refined) {
      if (!v.usable) {
        std::string r = v.reason;
        const size_t paren = r.find(" (");
        reasons[paren == std::string::npos ? r : r.substr(0, paren)]++;
      }
    }
    for (const auto& [r, n] : reasons) std::printf("rejected: %3d  %s\n", n, r.c_str());
    size_t intrinsics_index = 0;
    for (const auto& v : refined) {
      const size_t index = v.kind == ViewKind::kIntrinsics ? intrinsics_index++ : 0;
      std::vector<Eigen::Vector2d> e;
      for (size_t k = 0; k < v.ids.size(); ++k) {
        e.push_back(v.pixels[k] - truth.Pixel(capture.board, truth.CameraFromBoard(v, index), v.ids[k]));
      }
      if (getenv("NFP_DUMP") && v.image == getenv("NFP_DUMP")) {
        for (size_t k = 0; k < e.size(); ++k) {
          std::printf("id %2d px (%7.2f %7.2f) err (%+.3f %+.3f)\n", v.ids[k], v.pixels[k].x(), v.pixels[k].y(), e[k].x(), e[k].y());
        }
      }
      std::printf("  rms %6.3f", detect_truth::Rms(e));
      std::printf("  %-32s %s found %3d/%3d sharp %7.1f sat %.4f tilt %5.1f shift %.3f nominal %6.2f %s\n",
                  v.image.c_str(), v.usable ? "ok " : "REJ", v.diagnostics.corners_found,
                  v.diagnostics.corners_possible, v.diagnostics.sharpness, v.diagnostics.saturated_fraction,
                  v.diagnostics.board_tilt_deg, v.diagnostics.refine_shift_rms_px, v.diagnostics.nominal_offset_rms_px,
                  v.reason.c_str());
    }
    // Time per image: one thread, the gaps between progress calls.
    options.refine_corners = true;
    options.threads = 1;
    std::vector<double> seconds;
    auto last = std::chrono::steady_clock::now();
    DetectCapture(capture, options, [&](int, int) {
      const auto now = std::chrono::steady_clock::now();
      seconds.push_back(std::chrono::duration<double>(now - last).count());
      last = now;
    });
    std::sort(seconds.begin(), seconds.end());
    std::printf("time per image (1 thread, read + detect + refine): median %.1f ms, max %.1f ms over %zu images\n",
                1e3 * seconds[seconds.size() / 2], 1e3 * seconds.back(), seconds.size());
  } catch (const nfp::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
