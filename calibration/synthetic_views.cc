#include "synthetic_views.h"

#include <cmath>
#include <numbers>
#include <string>

namespace nfp::calibration::internal {

using acquisition::CameraIntrinsics;
using acquisition::Pose;

namespace {
// Views steeper than this are what detection would drop (DetectOptions'
// max_board_tilt_deg); the synthetic views mark them unusable the same way.
constexpr double kDetectMaxTiltDeg = 75;

// Synthetic detection: where the lens compresses the image radially by more
// than 4:1 (near the fold of a strong barrel lens) no detector finds corners.
constexpr double kMinRadialScale = 0.25;
constexpr double kRadialStep = 1e-6;  // relative step of the numeric radial derivative


}  // namespace

// The manifest a capture of `rig` would have (no files).
acquisition::CaptureManifest ManifestOf(const acquisition::RigSpec& rig, const acquisition::RigRealisation& real) {
  acquisition::CaptureManifest m;
  m.gantry = rig.gantry;
  m.nominal_camera = rig.camera;
  m.board = rig.board;
  m.luminaire_from_board = rig.luminaire_from_board;
  for (size_t i = 0; i < real.angles.size(); ++i) {
    acquisition::CapturePosition p;
    p.index = static_cast<int>(i);
    p.nominal_angles = real.angles[i];
    m.positions.push_back(p);
  }
  return m;
}

// Board corners through `camera` from `camera_from_board`, plus N(0, sigma)
// noise on each coordinate; corners outside the image are not seen.
ViewObservations Observe(const CameraIntrinsics& camera, const acquisition::CalibrationBoard& board,
                         const Pose& camera_from_board, double sigma_px, acquisition::PortableNormal& rng) {
  ViewObservations v;
  v.width_px = camera.width_px;
  v.height_px = camera.height_px;
  const auto& corners = board.corners_in_board();
  for (size_t k = 0; k < corners.size(); ++k) {
    const Eigen::Vector3d p = camera_from_board * corners[k];
    if (p.z() <= 0) continue;
    const Eigen::Vector2d x = p.head<2>() / p.z();
    const double r = x.norm();
    if (r > 0 && (camera.Distort(x * (1 + kRadialStep)).norm() - camera.Distort(x).norm()) / (r * kRadialStep) < kMinRadialScale) {
      continue;
    }
    const Eigen::Vector2d px = camera.Project(p) + sigma_px * Eigen::Vector2d(rng.Normal(), rng.Normal());
    if (px.x() < 0 || px.y() < 0 || px.x() > camera.width_px - 1 || px.y() > camera.height_px - 1) continue;
    v.ids.push_back(static_cast<int>(k));
    v.pixels.push_back(px);
  }
  const double tilt_deg = std::acos(std::abs(camera_from_board.rotation(2, 2))) * 180 / std::numbers::pi;
  v.usable = v.ids.size() >= 12 && tilt_deg <= kDetectMaxTiltDeg;
  if (!v.usable) v.reason = "synthetic: " + std::to_string(v.ids.size()) + " corners, tilt " + std::to_string(tilt_deg);
  return v;
}

// Observations of `rig` (positions limited to `max_positions` evenly
// spread, 0: all) with noise `sigma_px` drawn from `seed`.
Synthetic MakeSynthetic(const acquisition::RigSpec& rig, double sigma_px, uint64_t seed, int max_positions) {
  Synthetic s;
  s.rig = rig;
  s.real = acquisition::RealiseRig(rig);
  if (max_positions > 0 && max_positions < static_cast<int>(s.real.angles.size())) {
    acquisition::RigRealisation cut = s.real;
    cut.angles.clear();
    cut.true_camera_from_luminaire.clear();
    cut.nominal_camera_from_luminaire.clear();
    const size_t n = s.real.angles.size();
    for (int i = 0; i < max_positions; ++i) {
      const size_t j = static_cast<size_t>(i) * n / static_cast<size_t>(max_positions);
      cut.angles.push_back(s.real.angles[j]);
      cut.true_camera_from_luminaire.push_back(s.real.true_camera_from_luminaire[j]);
      cut.nominal_camera_from_luminaire.push_back(s.real.nominal_camera_from_luminaire[j]);
    }
    s.real = cut;
  }
  s.capture = ManifestOf(rig, s.real);
  acquisition::PortableNormal rng(seed);
  const std::vector<Pose> intrinsics = acquisition::IntrinsicsViewPoses(rig);
  for (size_t i = 0; i < intrinsics.size(); ++i) {
    ViewObservations v = Observe(s.real.true_camera, rig.board, intrinsics[i], sigma_px, rng);
    v.image = "intrinsics/" + std::to_string(i) + ".png";
    v.kind = ViewKind::kIntrinsics;
    s.views.push_back(v);
  }
  const Pose board_in_luminaire = rig.luminaire_from_board;
  for (size_t i = 0; i < s.real.angles.size(); ++i) {
    ViewObservations v =
        Observe(s.real.true_camera, rig.board, s.real.true_camera_from_luminaire[i] * board_in_luminaire, sigma_px, rng);
    v.image = "positions/" + std::to_string(i) + "/target.png";
    v.kind = ViewKind::kPosition;
    v.position = static_cast<int>(i);
    s.views.push_back(v);
  }
  return s;
}


}  // namespace nfp::calibration::internal
