#include "nfp/acquisition/rig.h"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "nfp/core/error.h"

namespace nfp::acquisition {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kMaxLength_m = 1e3;   // generous: a gantry, not a survey
constexpr double kMaxAngle_deg = 360;  // error means and sigmas
constexpr double kMaxOffset_m = 1.0;
constexpr double kMaxPrincipalPointError_px = 1e4;

NormalDistribution ParseNormal(const io::YamlMap& m, double max_abs) {
  NormalDistribution d;
  d.mean = m.Number("mean", 0.0, -max_abs, max_abs);
  d.sigma = m.Number("sigma", 0.0, max_abs);
  return d;
}

NormalDistribution3 ParseNormal3(const io::YamlMap& m, double max_abs) {
  NormalDistribution3 d;
  if (m.Has("mean")) {
    d.mean = m.Vector3("mean");
    if (d.mean.cwiseAbs().maxCoeff() > max_abs) m.Fail("mean", "each component must be in [-" + std::to_string(max_abs) + ", " + std::to_string(max_abs) + "]");
  }
  d.sigma = m.Number("sigma", 0.0, max_abs);
  return d;
}

Hemisphere ParseHemisphere(const io::YamlMap& m) {
  const std::string h = m.Choice("hemisphere", {"lower", "upper", "full"});
  return h == "lower" ? Hemisphere::kLower : h == "upper" ? Hemisphere::kUpper : Hemisphere::kFull;
}

}  // namespace

CalibrationBoard ParseBoard(const io::YamlMap& m) {
  BoardAppearance a;
  a.white_reflectance = m.Number("white_reflectance", a.white_reflectance, 0, 1);
  a.black_reflectance = m.Number("black_reflectance", a.black_reflectance, 0, 1);
  a.margin_m = m.Number("margin_m", a.margin_m, 0, kMaxOffset_m);
  const double square_m = m.Number("square_length_m", 1e-4, kMaxOffset_m);
  const std::string type = m.Choice("type", {"chessboard", "charuco"});
  try {
    if (type == "chessboard") {
      return CalibrationBoard::Chessboard(m.Integer("inner_corners_x", 2, 1000), m.Integer("inner_corners_y", 2, 1000),
                                          square_m, a);
    }
    const int sx = m.Integer("squares_x", 2, 1000), sy = m.Integer("squares_y", 2, 1000);
    const double marker_m = m.Number("marker_length_m", 1e-4, kMaxOffset_m);
    if (marker_m >= square_m) m.Fail("marker_length_m", "must be less than square_length_m");
    const std::string dict = m.Choice("dictionary", ArucoDictionaryNames());
    return CalibrationBoard::Charuco(sx, sy, square_m, marker_m, dict, a);
  } catch (const Error& e) {
    if (!e.info().file.empty()) throw;
    m.Fail("", e.info().field + ": " + e.info().rule);  // e.g. too many markers for the dictionary
  }
}

Pose ParsePose(const io::YamlMap& m) {
  const Eigen::Vector3d rvec = m.Vector3("rvec");
  const Eigen::Vector3d tvec = m.Vector3("tvec_m");
  if (rvec.norm() > 2 * std::numbers::pi) m.Fail("rvec", "rotation angle |rvec| must be at most 2 pi radians");
  if (tvec.cwiseAbs().maxCoeff() > kMaxLength_m) m.Fail("tvec_m", "must be within 1 km");
  return Pose::FromRvecTvec(rvec, tvec);
}

RigSpec ParseRigSpec(const io::YamlMap& root) {
  RigSpec rig;
  rig.file = root.file();
  root.Integer("format_version", kRigFormatVersion, kRigFormatVersion);
  rig.name = root.String("name");
  rig.seed = static_cast<uint64_t>(root.Integer("seed", 0, std::numeric_limits<int>::max()));

  const io::YamlMap gantry = root.Map("gantry");
  rig.gantry.arm_length_m = gantry.Number("arm_length_m", 1e-3, kMaxLength_m);
  if (gantry.Has("center_in_luminaire_m")) {
    rig.gantry.center_in_luminaire_m = gantry.Vector3("center_in_luminaire_m");
    if (rig.gantry.center_in_luminaire_m.cwiseAbs().maxCoeff() > kMaxLength_m) {
      gantry.Fail("center_in_luminaire_m", "must be within 1 km");
    }
  }

  const io::YamlMap positions = root.Map("positions");
  const std::string layout = positions.Choice("layout", {"equal_area", "lat_lon"});
  rig.positions.hemisphere = ParseHemisphere(positions);
  if (layout == "equal_area") {
    rig.positions.layout = PositionLayout::kEqualArea;
    rig.positions.count = positions.Integer("count", rig.positions.hemisphere == Hemisphere::kFull ? 2 : 1, 100000);
  } else {
    rig.positions.layout = PositionLayout::kLatLon;
    rig.positions.lat_step_deg = positions.Number("lat_step_deg", 1e-3, 90);
    rig.positions.lon_step_deg = positions.Number("lon_step_deg", 1e-3, 360);
  }

  if (root.Has("errors")) {
    const io::YamlMap e = root.Map("errors");
    auto scalar = [&](const char* key, double max_abs) {
      return e.Has(key) ? ParseNormal(e.Map(key), max_abs) : NormalDistribution{};
    };
    auto vector = [&](const char* key, double max_abs) {
      return e.Has(key) ? ParseNormal3(e.Map(key), max_abs) : NormalDistribution3{};
    };
    rig.errors.azimuth_offset_deg = scalar("azimuth_offset_deg", kMaxAngle_deg);
    rig.errors.elevation_offset_deg = scalar("elevation_offset_deg", kMaxAngle_deg);
    rig.errors.arm_length_error_m = scalar("arm_length_error_m", kMaxOffset_m);
    rig.errors.mount_offset_m = vector("mount_offset_m", kMaxOffset_m);
    rig.errors.mount_tilt_deg = vector("mount_tilt_deg", kMaxAngle_deg);
    rig.errors.jitter_deg = scalar("jitter_deg", kMaxAngle_deg);
    if (e.Has("camera")) {
      const io::YamlMap c = e.Map("camera");
      if (c.Has("focal_length_rel")) rig.camera_errors.focal_length_rel = ParseNormal(c.Map("focal_length_rel"), 0.5);
      if (c.Has("principal_point_px")) {
        rig.camera_errors.principal_point_px = ParseNormal(c.Map("principal_point_px"), kMaxPrincipalPointError_px);
      }
      if (c.Has("distortion_sigma")) {
        rig.camera_errors.distortion_sigma = c.Numbers("distortion_sigma");
        if (rig.camera_errors.distortion_sigma.size() > static_cast<size_t>(kDistortionCoefficients)) {
          c.Fail("distortion_sigma", "at most 12 values (OpenCV order)");
        }
        for (double sigma : rig.camera_errors.distortion_sigma) {
          if (!(sigma >= 0 && sigma <= 10)) c.Fail("distortion_sigma", "each sigma must be in [0, 10]");
        }
      }
    }
  }

  rig.camera = ParseCameraIntrinsics(root.Map("camera"));
  rig.sensor = ParseSensorModel(root.Map("sensor"));

  const io::YamlMap board = root.Map("board");
  rig.board = ParseBoard(board);
  rig.luminaire_from_board = ParsePose(board.Map("luminaire_from_board"));

  if (root.Has("intrinsics")) {
    const io::YamlMap in = root.Map("intrinsics");
    rig.intrinsics.views = in.Integer("views", 1, 10000);
    rig.intrinsics.distance_min_m = in.Number("distance_min_m", 1e-3, kMaxLength_m);
    rig.intrinsics.distance_max_m = in.Number("distance_max_m", 1e-3, kMaxLength_m);
    if (rig.intrinsics.distance_max_m < rig.intrinsics.distance_min_m) {
      in.Fail("distance_max_m", "must be >= distance_min_m");
    }
    rig.intrinsics.max_tilt_deg = in.Number("max_tilt_deg", 0, 80);
  }

  const io::YamlMap ex = root.Map("exposures");
  rig.exposures.target_s = ex.Number("target_s", 1e-7, 1e3);
  rig.exposures.luminance_s = ex.Numbers("luminance_s");
  if (rig.exposures.luminance_s.empty()) ex.Fail("luminance_s", "must list at least one exposure");
  for (double t : rig.exposures.luminance_s) {
    if (!(t >= 1e-7 && t <= 1e3)) ex.Fail("luminance_s", "each exposure must be in [1e-7, 1e3] s");
  }

  if (root.Has("defects")) rig.defects = ParseSensorDefects(root.Map("defects"));
  if (root.Has("calibration_frames")) rig.calibration_frames = ParseCalibrationFrameSpec(root.Map("calibration_frames"));
  root.CheckAllKeysUsed();
  return rig;
}

RigSpec LoadRigSpec(const std::filesystem::path& path) { return ParseRigSpec(io::YamlMap::LoadFile(path)); }

CameraIntrinsics DrawTrueCamera(const CameraIntrinsics& nominal, const CameraErrorModel& model, uint64_t seed) {
  auto check = [](const std::string& field, double sigma) {
    if (!std::isfinite(sigma) || sigma < 0) {
      ErrorInfo info;
      info.section = "errors.camera";
      info.field = field;
      info.value = std::to_string(sigma);
      info.rule = "sigma must be finite and >= 0";
      throw Error(info);
    }
  };
  check("focal_length_rel", model.focal_length_rel.sigma);
  check("principal_point_px", model.principal_point_px.sigma);
  if (model.distortion_sigma.size() > nominal.distortion.size()) check("distortion_sigma", -1);
  for (double sigma : model.distortion_sigma) check("distortion_sigma", sigma);
  PortableNormal rng(seed, RigStream::kCameraErrors);
  CameraIntrinsics c = nominal;
  const double focal = model.focal_length_rel.mean + model.focal_length_rel.sigma * rng.Normal();
  c.fx = nominal.fx * (1 + focal);
  c.fy = nominal.fy * (1 + focal);
  c.cx = nominal.cx + model.principal_point_px.mean + model.principal_point_px.sigma * rng.Normal();
  c.cy = nominal.cy + model.principal_point_px.mean + model.principal_point_px.sigma * rng.Normal();
  for (size_t i = 0; i < model.distortion_sigma.size(); ++i) {
    c.distortion[i] = nominal.distortion[i] + model.distortion_sigma[i] * rng.Normal();
  }
  return c;
}

RigRealisation RealiseRig(const RigSpec& rig) {
  RigRealisation r;
  r.true_camera = DrawTrueCamera(rig.camera, rig.camera_errors, rig.seed);
  r.angles = GantryPositions(rig.positions);
  r.errors = DrawGantryErrors(rig.errors, static_cast<int>(r.angles.size()), rig.seed);
  for (size_t i = 0; i < r.angles.size(); ++i) {
    r.nominal_camera_from_luminaire.push_back(NominalCameraFromLuminaire(rig.gantry, r.angles[i]));
    r.true_camera_from_luminaire.push_back(
        TrueCameraFromLuminaire(rig.gantry, r.angles[i], r.errors, static_cast<int>(i)));
  }
  return r;
}

std::vector<Pose> IntrinsicsViewPoses(const RigSpec& rig) {
  PortableNormal rng(rig.seed, RigStream::kIntrinsicsViews);
  const auto& in = rig.intrinsics;
  const auto& cam = rig.camera;
  const Eigen::Vector2d center_m = rig.board.pattern_center_m();
  std::vector<Pose> out;
  for (int v = 0; v < in.views; ++v) {
    const double px = cam.width_px * (0.25 + 0.5 * rng.Uniform());
    const double py = cam.height_px * (0.25 + 0.5 * rng.Uniform());
    const double distance = in.distance_min_m + (in.distance_max_m - in.distance_min_m) * rng.Uniform();
    const Eigen::Vector3d ray = Eigen::Vector3d((px - cam.cx) / cam.fx, (py - cam.cy) / cam.fy, 1.0).normalized();
    const double tilt = in.max_tilt_deg * rng.Uniform() * kDegToRad;
    const double axis_angle = 2 * std::numbers::pi * rng.Uniform();
    const double roll = (-30 + 60 * rng.Uniform()) * kDegToRad;
    // Facing the camera: board z along the camera's z; tilt about an in-plane axis, then roll.
    const Eigen::Matrix3d rotation =
        Eigen::AngleAxisd(tilt, Eigen::Vector3d(std::cos(axis_angle), std::sin(axis_angle), 0)).toRotationMatrix() *
        Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Vector3d center_in_camera = distance * ray;
    // Board centre maps to center_in_camera.
    const Eigen::Vector3d translation = center_in_camera - rotation * Eigen::Vector3d(center_m.x(), center_m.y(), 0);
    out.push_back({rotation, translation});
  }
  return out;
}

}  // namespace nfp::acquisition
