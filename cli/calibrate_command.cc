// nfp calibrate: a capture directory (or a plain folder of board photos) in,
// calibration.yaml out, with a readable summary of what was chosen and why.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <functional>
#include <optional>

#include "cli/commands.h"
#include "cli/progress.h"
#include "nfp/acquisition/capture_manifest.h"
#include "nfp/calibration/calibrate.h"
#include "nfp/calibration/detect.h"
#include "nfp/core/error.h"

namespace nfp::cli {
namespace {

namespace fs = std::filesystem;
using calibration::Calibration;
using calibration::CalibrateSummary;

struct CalibrateArgs {
  std::string capture;
  std::string images;
  std::string board;
  std::string output;
  std::string lens = "auto";
  std::string rig = "auto";
  std::string solver = "sparse_schur";
  int folds = 5;
  int threads = 0;
};

double Sigma(const Calibration& c, const std::string& name) {
  for (size_t i = 0; i < c.global_names.size(); ++i) {
    if (c.global_names[i] == name && c.has_covariance()) {
      return std::sqrt(c.global_covariance(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(i)));
    }
  }
  return std::nan("");
}

void PrintSummary(const Calibration& c, const CalibrateSummary& s, const calibration::OpenCvDefaultComparison& opencv) {
  std::printf("  views         %d used, %d dropped\n", s.views_used, s.views_dropped);
  for (const calibration::ViewOutcome& v : s.views) {
    if (!v.used) std::printf("    dropped     %s: %s\n", v.image.c_str(), v.reason.c_str());
  }
  std::printf("  ladder        %-10s %-17s %6s %9s %9s %8s %4s  verdict\n", "lens", "rig", "params", "train px", "held px",
              "|k|/sig", "mono");
  for (const calibration::ModelScore& m : c.ladder) {
    std::printf("                %-10s %-17s %6d %9.4f %9.4f %8.2f %4s  %s\n", calibration::LensModelName(m.lens).c_str(),
                calibration::RigModelName(m.rig).c_str(), m.parameters, m.train_rms_px, m.holdout_rms_px,
                m.max_significance, m.monotonic ? "yes" : "no", m.verdict.c_str());
  }
  std::printf("  model         %s, %s\n", calibration::LensModelName(c.lens_model).c_str(),
              calibration::RigModelName(c.rig_model).c_str());
  std::printf("  why           %s\n", c.choice.c_str());
  if (opencv.differs) std::printf("  vs OpenCV     %s\n", opencv.text.c_str());
  const acquisition::CameraIntrinsics& k = c.camera;
  std::printf("  intrinsics    fx %.3f ± %.3f  fy %.3f ± %.3f  cx %.3f ± %.3f  cy %.3f ± %.3f px\n", k.fx, Sigma(c, "fx"), k.fy,
              Sigma(c, "fy"), k.cx, Sigma(c, "cx"), k.cy, Sigma(c, "cy"));
  for (int i : calibration::FreeDistortionCoefficients(c.lens_model)) {
    const std::string name = calibration::DistortionName(i);
    std::printf("  distortion    %-3s %+.6g ± %.2g\n", name.c_str(), k.distortion[static_cast<size_t>(i)], Sigma(c, name));
  }
  if (c.rig_model == calibration::RigModel::kParametricGantry) {
    const calibration::GantryParameters& g = c.gantry;
    std::printf("  gantry        azimuth offset %.4f ± %.4f deg; mount offset (%.2f, %.2f, %.2f) mm, tilt (%.3f, %.3f, %.3f) deg\n",
                g.azimuth_offset_deg, Sigma(c, "azimuth_offset_deg"), 1000 * g.mount_offset_m.x(),
                1000 * g.mount_offset_m.y(), 1000 * g.mount_offset_m.z(), g.mount_tilt_deg.x(), g.mount_tilt_deg.y(),
                g.mount_tilt_deg.z());
  }
  std::printf("  residuals     RMS %.4f px, sigma %.4f px per coordinate (%d corners, %d degrees of freedom)\n",
              c.residual_rms_px, c.residual_sigma_px, c.observations, c.degrees_of_freedom);
  std::printf("  uncertainty   projection %.4f px, ray %.4f mm at the working distance\n", c.projection_sigma_px,
              c.ray_sigma_mm);
  std::printf("  solver        %d Ceres solves, %.1f s\n", s.solves, s.seconds);
  std::printf("  status        %s\n", s.message.c_str());
}

int RunCalibrate(const CalibrateArgs& a) {
  calibration::CalibrateOptions options;
  if (a.lens != "auto") options.lens = calibration::ParseLensModel(a.lens);
  if (a.rig != "auto") options.rig = calibration::ParseRigModel(a.rig);
  options.linear_solver = calibration::ParseLinearSolver(a.solver);
  options.holdout_folds = a.folds;
  options.threads = a.threads;
  options.Validate();
  calibration::DetectOptions detect;
  detect.threads = a.threads;
  StagedProgress progress;
  CalibrateSummary summary;
  Calibration c;
  calibration::OpenCvDefaultComparison opencv;
  if (!a.images.empty()) {
    if (!a.capture.empty()) throw Error({.field = "--images", .rule = "give a capture directory or --images, not both"});
    if (a.board.empty()) throw Error({.field = "--board", .rule = "--images needs --board, e.g. chessboard:9x6:0.025"});
    const acquisition::CalibrationBoard board = calibration::ParseBoardSpec(a.board);
    std::printf("calibrate  images %s (board %s) -> %s\n", a.images.c_str(), a.board.c_str(), a.output.c_str());
    const std::vector<calibration::ViewObservations> views = calibration::DetectImageFolder(
        a.images, board, detect, [&](int done, int total) { progress("detect", done, total); });
    progress.Finish();
    c = calibration::Calibrate(views, nullptr, board, options, &summary);
    if (summary.usable && !options.lens) opencv = calibration::CompareWithOpenCvDefault(c, views, nullptr, board, options);
  } else {
    if (a.capture.empty()) throw Error({.field = "CAPTURE_DIR", .rule = "give a capture directory or --images DIR"});
    const acquisition::CaptureManifest capture = acquisition::ReadCaptureManifest(a.capture);
    std::printf("calibrate  capture %s (%zu positions, %zu intrinsics views) -> %s\n", a.capture.c_str(),
                capture.positions.size(), capture.intrinsics.size(), a.output.c_str());
    const std::vector<calibration::ViewObservations> views = calibration::DetectCapture(
        capture, detect, [&](int done, int total) { progress("detect", done, total); });
    progress.Finish();
    c = calibration::Calibrate(views, &capture, capture.board, options, &summary);
    if (summary.usable && !options.lens) {
      opencv = calibration::CompareWithOpenCvDefault(c, views, &capture, capture.board, options);
    }
  }
  PrintSummary(c, summary, opencv);
  if (!summary.usable) {
    throw Error({.field = "calibration", .value = a.output,
                 .rule = "not usable, nothing written: " + summary.message});
  }
  calibration::WriteCalibrationYaml(a.output, c);
  std::printf("  wrote         %s\n", a.output.c_str());
  return 0;
}

}  // namespace

void SetupCalibrate(CLI::App& app, Run& run) {
  auto a = std::make_shared<CalibrateArgs>();
  app.add_option("CAPTURE_DIR", a->capture, "capture directory (capture.yaml)");
  app.add_option("--images", a->images, "a plain folder of board photos instead of a capture");
  app.add_option("--board", a->board, "with --images: chessboard:COLSxROWS:SQUARE_M (inner corners) or "
                                      "charuco:SQUARES_XxSQUARES_Y:SQUARE_M:MARKER_M:DICTIONARY");
  app.add_option("-o,--output", a->output, "calibration.yaml to write")->required();
  app.add_option("--lens", a->lens, "auto (climb the ladder), none, k1, k1k2, k1k2p, k1k2pk3, rational, thin_prism")
      ->capture_default_str();
  app.add_option("--rig", a->rig, "auto, free_poses, parametric_gantry")->capture_default_str();
  app.add_option("--folds", a->folds, "held-out folds over views (0: none; needs --lens and --rig)")->capture_default_str();
  app.add_option("--solver", a->solver, "Ceres linear solver: dense_schur, sparse_schur, iterative_schur, sparse_normal_cholesky")
      ->capture_default_str();
  app.add_option("--threads", a->threads, "threads (0: all cores)")->check(CLI::NonNegativeNumber);
  app.callback([&run, a] { run = [a] { return RunCalibrate(*a); }; });
}

}  // namespace nfp::cli
