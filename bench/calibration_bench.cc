// Calibration speed against accuracy (issue 4, item 7): time and error
// against the truth for each lens model, number of gantry positions, Ceres
// linear solver, OpenCV's calibrateCamera alone, and the whole automatic
// ladder. Synthetic observations of the default rig (0.1 px noise, fixed
// seed), one thread. scripts/calibration_bench.py tables the medians in
// docs/calibration.md.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>
#include <opencv2/calib3d.hpp>

#include "../calibration/synthetic_views.h"
#include "nfp/calibration/calibrate.h"

namespace nfp::calibration {
namespace {

constexpr double kNoisePx = 0.1;
constexpr uint64_t kSeed = 11;

const internal::Synthetic& Data(int positions) {
  static std::map<int, internal::Synthetic> cache;
  auto it = cache.find(positions);
  if (it != cache.end()) return it->second;
  const acquisition::RigSpec rig = acquisition::LoadRigSpec(std::filesystem::path(NFP_SIM_RIGS_DIR) / "default.yaml");
  return cache[positions] = internal::MakeSynthetic(rig, kNoisePx, kSeed, positions);
}

// Error counters against the truth.
void Report(benchmark::State& state, const internal::Synthetic& s, const acquisition::CameraIntrinsics& cam,
            const Calibration* c) {
  const acquisition::CameraIntrinsics& t = s.real.true_camera;
  state.counters["fx_err_ppm"] = 1e6 * std::abs(cam.fx / t.fx - 1);
  state.counters["pp_err_px"] = std::hypot(cam.cx - t.cx, cam.cy - t.cy);
  if (c == nullptr) return;
  double r2 = 0;
  int n = 0;
  for (size_t i = 0; i < c->positions.size(); ++i) {
    if (!c->positions[i].used) continue;
    const Eigen::Matrix3d d = c->positions[i].camera_from_luminaire.rotation * s.real.true_camera_from_luminaire[i].rotation.transpose();
    r2 += std::pow(Eigen::AngleAxisd(d).angle() * 180 / std::numbers::pi, 2);
    ++n;
  }
  state.counters["rot_rms_mdeg"] = n > 0 ? 1000 * std::sqrt(r2 / n) : std::nan("");
  state.counters["rms_px"] = c->residual_rms_px;
  state.counters["proj_sigma_px"] = c->projection_sigma_px;
  state.counters["views"] = static_cast<double>(s.views.size());
}

void RunCalibrate(benchmark::State& state, int positions, const CalibrateOptions& o) {
  const internal::Synthetic& s = Data(positions);
  Calibration c;
  for (auto _ : state) {
    // The result is used below; benchmark::DoNotOptimize on a double member
    // miscompiled here (GCC 12, benchmark 1.7's "+m,r" constraint: fx read 0).
    c = Calibrate(s.views, &s.capture, s.rig.board, o);
  }
  Report(state, s, c.camera, &c);
}

CalibrateOptions Fixed(LensModel lens, LinearSolver solver = LinearSolver::kSparseSchur) {
  CalibrateOptions o;
  o.lens = lens;
  o.rig = RigModel::kFreePoses;
  o.holdout_folds = 0;
  o.linear_solver = solver;
  o.threads = 1;
  return o;
}

// One lens model (fixed), 40 positions.
void BM_Lens(benchmark::State& state) { RunCalibrate(state, 40, Fixed(static_cast<LensModel>(state.range(0)))); }
BENCHMARK(BM_Lens)->ArgName("lens")->DenseRange(0, kLensModelCount - 1)->Unit(benchmark::kMillisecond)->Iterations(1);

// k1k2p with 10 .. 80 positions (plus the 12 intrinsics views).
void BM_Positions(benchmark::State& state) {
  RunCalibrate(state, static_cast<int>(state.range(0)), Fixed(LensModel::kK1K2P));
}
BENCHMARK(BM_Positions)->ArgName("n")->Arg(10)->Arg(20)->Arg(40)->Arg(80)->Unit(benchmark::kMillisecond)->Iterations(1);

// Ceres's linear solvers, k1k2p, 80 positions.
void BM_Solver(benchmark::State& state) {
  RunCalibrate(state, 80, Fixed(LensModel::kK1K2P, static_cast<LinearSolver>(state.range(0))));
}
BENCHMARK(BM_Solver)->ArgName("s")->DenseRange(0, 3)->Unit(benchmark::kMillisecond)->Iterations(1);

// The whole automatic ladder (lens and rig) with 5 held-out folds, 80 positions.
void BM_Auto(benchmark::State& state) {
  CalibrateOptions o;
  o.threads = 1;
  RunCalibrate(state, 80, o);
}
BENCHMARK(BM_Auto)->Unit(benchmark::kMillisecond)->Iterations(1);

// The whole automatic ladder against the number of positions (issue 16): the
// default rig laid out with `n` equal-area positions, two threads. The
// counters say how many Ceres solves it ran; the growth is read against the
// n:80 row of the same run (scripts/scaling.py fits the exponent).
const internal::Synthetic& Layout(int positions) {
  static std::map<int, internal::Synthetic> cache;
  auto it = cache.find(positions);
  if (it != cache.end()) return it->second;
  acquisition::RigSpec rig = acquisition::LoadRigSpec(std::filesystem::path(NFP_SIM_RIGS_DIR) / "default.yaml");
  rig.positions.count = positions;
  return cache[positions] = internal::MakeSynthetic(rig, kNoisePx, kSeed);
}

void BM_AutoPositions(benchmark::State& state) {
  const internal::Synthetic& s = Layout(static_cast<int>(state.range(0)));
  CalibrateOptions o;
  o.threads = 2;
  Calibration c;
  CalibrateSummary summary;
  for (auto _ : state) c = Calibrate(s.views, &s.capture, s.rig.board, o, &summary);
  Report(state, s, c.camera, &c);
  state.SetLabel(LensModelName(c.lens_model) + " " + RigModelName(c.rig_model));
  state.counters["solves"] = summary.solves;
  state.counters["positions"] = static_cast<double>(s.capture.positions.size());
}
BENCHMARK(BM_AutoPositions)->ArgName("n")->Arg(30)->Arg(80)->Arg(320)->Arg(1280)->Arg(5120)->Arg(10000)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();

// OpenCV's calibrateCamera alone (k1 k2 p1 p2, every usable view as an
// independent board view), 80 positions: the starting point, without the
// gantry's known board mount or Ceres.
void BM_CalibrateCameraOnly(benchmark::State& state) {
  const internal::Synthetic& s = Data(80);
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  for (const ViewObservations& v : s.views) {
    if (!v.usable) continue;
    object.emplace_back();
    image.emplace_back();
    for (size_t k = 0; k < v.ids.size(); ++k) {
      const Eigen::Vector3d& b = s.rig.board.corners_in_board()[static_cast<size_t>(v.ids[k])];
      object.back().emplace_back(static_cast<float>(b.x()), static_cast<float>(b.y()), 0.f);
      image.back().emplace_back(static_cast<float>(v.pixels[k].x()), static_cast<float>(v.pixels[k].y()));
    }
  }
  acquisition::CameraIntrinsics cam = s.real.true_camera;
  for (auto _ : state) {
    cv::Mat k, d;
    std::vector<cv::Mat> rv, tv;
    cv::calibrateCamera(object, image, cv::Size(cam.width_px, cam.height_px), k, d, rv, tv, cv::CALIB_FIX_K3);
    cam.fx = k.at<double>(0, 0);
    cam.fy = k.at<double>(1, 1);
    cam.cx = k.at<double>(0, 2);
    cam.cy = k.at<double>(1, 2);
  }
  Report(state, s, cam, nullptr);
}
BENCHMARK(BM_CalibrateCameraOnly)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
}  // namespace nfp::calibration
