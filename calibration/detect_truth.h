// Ground truth for detection tests and evaluation (never for calibration):
// where the simulator's true camera sees each board corner of each view of a
// simulated capture, from truth/camera_poses.yaml, truth/rig.yaml (the
// intrinsics views' poses) and the manifest's board mount.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "nfp/acquisition/capture_manifest.h"
#include "nfp/acquisition/poses_yaml.h"
#include "nfp/acquisition/rig.h"
#include "nfp/calibration/observations.h"

namespace nfp::calibration::detect_truth {

struct DetectTruth {
  acquisition::CameraIntrinsics camera;
  std::vector<acquisition::Pose> intrinsics_camera_from_board;
  std::vector<acquisition::Pose> positions_camera_from_board;

  static DetectTruth Load(const acquisition::CaptureManifest& capture) {
    DetectTruth t;
    const auto poses = acquisition::ReadCameraPosesYaml(capture.directory / "truth" / "camera_poses.yaml");
    t.camera = poses.true_camera;
    t.intrinsics_camera_from_board = acquisition::IntrinsicsViewPoses(acquisition::LoadRigSpec(capture.directory / "truth" / "rig.yaml"));
    for (const auto& p : poses.true_camera_from_luminaire) t.positions_camera_from_board.push_back(p * capture.luminaire_from_board);
    return t;
  }

  const acquisition::Pose& CameraFromBoard(const ViewObservations& v, size_t intrinsics_index) const {
    return v.kind == ViewKind::kPosition ? positions_camera_from_board.at(static_cast<size_t>(v.position))
                                         : intrinsics_camera_from_board.at(intrinsics_index);
  }

  // The true pixel of corner `id` in a view.
  Eigen::Vector2d Pixel(const acquisition::CalibrationBoard& board, const acquisition::Pose& camera_from_board,
                        int id) const {
    return camera.Project(camera_from_board * board.corners_in_board().at(static_cast<size_t>(id)));
  }
};

// Errors (found - true) of every corner of the views of `kind` of a
// DetectCapture result (all views, in its order), in order.
inline std::vector<Eigen::Vector2d> CornerErrors(const acquisition::CaptureManifest& capture, const DetectTruth& truth,
                                                 const std::vector<ViewObservations>& views, ViewKind kind,
                                                 bool usable_only) {
  std::vector<Eigen::Vector2d> out;
  size_t intrinsics_index = 0;
  for (const ViewObservations& v : views) {
    const size_t index = v.kind == ViewKind::kIntrinsics ? intrinsics_index++ : 0;
    if (v.kind != kind || (usable_only && !v.usable)) continue;
    const auto& pose = truth.CameraFromBoard(v, index);
    for (size_t k = 0; k < v.ids.size(); ++k) out.push_back(v.pixels[k] - truth.Pixel(capture.board, pose, v.ids[k]));
  }
  return out;
}

inline double Rms(const std::vector<Eigen::Vector2d>& e) {
  double s = 0;
  for (const auto& x : e) s += x.squaredNorm();
  return e.empty() ? std::nan("") : std::sqrt(s / static_cast<double>(e.size()));
}

}  // namespace nfp::calibration::detect_truth
