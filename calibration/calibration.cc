#include "nfp/calibration/calibration.h"

#include <Eigen/Eigenvalues>
#include <array>
#include <cmath>
#include <numbers>
#include <set>
#include <sstream>

#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/io/yaml.h"

namespace nfp::calibration {
namespace {

constexpr std::array<const char*, kLensModelCount> kLensNames = {"none",    "k1",       "k1k2",      "k1k2p",
                                                                  "k1k2pk3", "rational", "thin_prism"};
constexpr std::array<const char*, acquisition::kDistortionCoefficients> kDistortionNames = {
    "k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6", "s1", "s2", "s3", "s4"};

constexpr std::array<const char*, 9> kGantryNames = {
    "azimuth_offset_deg", "elevation_offset_deg", "arm_length_error_m", "mount_offset_x_m", "mount_offset_y_m",
    "mount_offset_z_m",   "mount_tilt_x_deg",     "mount_tilt_y_deg",   "mount_tilt_z_deg"};

// The storage of a named global parameter inside `c`; nullptr for an unknown name.
double* GlobalSlot(Calibration& c, const std::string& name) {
  if (name == "fx") return &c.camera.fx;
  if (name == "fy") return &c.camera.fy;
  if (name == "cx") return &c.camera.cx;
  if (name == "cy") return &c.camera.cy;
  for (size_t i = 0; i < kDistortionNames.size(); ++i) {
    if (name == kDistortionNames[i]) return &c.camera.distortion[i];
  }
  GantryParameters& g = c.gantry;
  double* gantry[] = {&g.azimuth_offset_deg, &g.elevation_offset_deg, &g.arm_length_error_m,
                      &g.mount_offset_m.x(), &g.mount_offset_m.y(),    &g.mount_offset_m.z(),
                      &g.mount_tilt_deg.x(), &g.mount_tilt_deg.y(),    &g.mount_tilt_deg.z()};
  for (size_t i = 0; i < kGantryNames.size(); ++i) {
    if (name == kGantryNames[i]) return gantry[i];
  }
  return nullptr;
}

std::string Choices(const auto& names) {
  std::string out;
  for (const char* n : names) out += (out.empty() ? "" : ", ") + std::string(n);
  return out;
}

}  // namespace

std::vector<int> FreeDistortionCoefficients(LensModel model) {
  switch (model) {
    case LensModel::kNone: return {};
    case LensModel::kK1: return {0};
    case LensModel::kK1K2: return {0, 1};
    case LensModel::kK1K2P: return {0, 1, 2, 3};
    case LensModel::kK1K2PK3: return {0, 1, 2, 3, 4};
    case LensModel::kRational: return {0, 1, 2, 3, 4, 5, 6, 7};
    case LensModel::kThinPrism: return {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11};
  }
  NFP_CHECK(false);
  return {};
}

std::string LensModelName(LensModel model) { return kLensNames[static_cast<size_t>(model)]; }

LensModel ParseLensModel(const std::string& name) {
  for (size_t i = 0; i < kLensNames.size(); ++i) {
    if (name == kLensNames[i]) return static_cast<LensModel>(i);
  }
  throw Error({.field = "lens_model", .value = name, .rule = "must be one of " + Choices(kLensNames)});
}

const char* DistortionName(int i) {
  NFP_CHECK(i >= 0 && i < acquisition::kDistortionCoefficients);
  return kDistortionNames[static_cast<size_t>(i)];
}

std::string RigModelName(RigModel model) {
  return model == RigModel::kFreePoses ? "free_poses" : "parametric_gantry";
}

RigModel ParseRigModel(const std::string& name) {
  if (name == "free_poses") return RigModel::kFreePoses;
  if (name == "parametric_gantry") return RigModel::kParametricGantry;
  throw Error({.field = "rig_model", .value = name, .rule = "must be one of free_poses, parametric_gantry"});
}

std::vector<std::string> GlobalParameterNames(LensModel lens, RigModel rig) {
  std::vector<std::string> names = {"fx", "fy", "cx", "cy"};
  for (int i : FreeDistortionCoefficients(lens)) names.emplace_back(DistortionName(i));
  if (rig == RigModel::kParametricGantry) names.insert(names.end(), kGantryNames.begin(), kGantryNames.end());
  return names;
}

Eigen::VectorXd Calibration::GlobalParameters() const {
  Calibration copy = *this;
  Eigen::VectorXd out(static_cast<Eigen::Index>(global_names.size()));
  for (size_t i = 0; i < global_names.size(); ++i) {
    const double* slot = GlobalSlot(copy, global_names[i]);
    if (!slot) throw Error({.field = "global_names", .value = global_names[i], .rule = "unknown parameter name"});
    out[static_cast<Eigen::Index>(i)] = *slot;
  }
  return out;
}

std::vector<acquisition::Pose> GantryPoses(const Calibration& c) {
  acquisition::GantryErrors errors;
  errors.azimuth_offset_deg = c.gantry.azimuth_offset_deg;
  errors.elevation_offset_deg = c.gantry.elevation_offset_deg;
  errors.arm_length_error_m = c.gantry.arm_length_error_m;
  errors.mount_offset_m = c.gantry.mount_offset_m;
  errors.mount_tilt_deg = c.gantry.mount_tilt_deg;
  errors.jitter_deg.assign(c.positions.size(), Eigen::Vector2d::Zero());
  std::vector<acquisition::Pose> poses;
  for (size_t i = 0; i < c.positions.size(); ++i) {
    poses.push_back(acquisition::TrueCameraFromLuminaire(c.nominal_gantry, c.positions[i].nominal_angles, errors,
                                                         static_cast<int>(i)));
  }
  return poses;
}

Calibration KnownCalibration(const acquisition::CameraIntrinsics& camera,
                             const std::vector<acquisition::Pose>& camera_from_luminaire,
                             const std::vector<acquisition::GantryAngles>& angles) {
  NFP_CHECK(angles.empty() || angles.size() == camera_from_luminaire.size());
  Calibration c;
  c.lens_model = LensModel::kThinPrism;  // all 12 coefficients as given
  c.camera = camera;
  for (size_t i = 0; i < camera_from_luminaire.size(); ++i) {
    PositionCalibration p;
    p.index = static_cast<int>(i);
    if (!angles.empty()) p.nominal_angles = angles[i];
    p.used = true;
    p.camera_from_luminaire = camera_from_luminaire[i];
    c.positions.push_back(p);
  }
  c.choice = "given (not estimated)";
  return c;
}

Calibration WithParameters(const Calibration& base, const Eigen::VectorXd& global,
                           const std::vector<Eigen::Matrix<double, 6, 1>>& pose_delta) {
  if (static_cast<size_t>(global.size()) != base.global_names.size()) {
    throw Error({.field = "global", .value = std::to_string(global.size()),
                 .rule = "must have one value per global parameter (" + std::to_string(base.global_names.size()) + ")"});
  }
  if (!pose_delta.empty() && pose_delta.size() != base.positions.size()) {
    throw Error({.field = "pose_delta", .value = std::to_string(pose_delta.size()),
                 .rule = "must be empty or have one entry per position"});
  }
  Calibration c = base;
  for (size_t i = 0; i < c.global_names.size(); ++i) {
    double* slot = GlobalSlot(c, c.global_names[i]);
    if (!slot) throw Error({.field = "global_names", .value = c.global_names[i], .rule = "unknown parameter name"});
    *slot = global[static_cast<Eigen::Index>(i)];
  }
  if (c.rig_model == RigModel::kParametricGantry) {
    const std::vector<acquisition::Pose> poses = GantryPoses(c);
    for (size_t i = 0; i < c.positions.size(); ++i) c.positions[i].camera_from_luminaire = poses[i];
  } else if (!pose_delta.empty()) {
    for (size_t i = 0; i < c.positions.size(); ++i) {
      PositionCalibration& p = c.positions[i];
      if (!p.used) continue;
      const Eigen::Vector3d r = p.camera_from_luminaire.rvec() + pose_delta[i].head<3>();
      const Eigen::Vector3d t = p.camera_from_luminaire.translation + pose_delta[i].tail<3>();
      p.camera_from_luminaire = acquisition::Pose::FromRvecTvec(r, t);
    }
  }
  return c;
}

namespace {

// A symmetric positive semi-definite matrix's square root A (C = A A^T) and
// pseudo-inverse, from its eigen-decomposition; eigenvalues below a relative
// 1e-12 count as zero (gauge directions), a clearly negative one is an error.
struct PsdFactors {
  Eigen::MatrixXd sqrt;
  Eigen::MatrixXd pinv;
};

PsdFactors FactorPsd(const Eigen::MatrixXd& c, const std::string& field) {
  constexpr double kRelativeZero = 1e-12;  // double precision of an eigen-decomposition
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (c + c.transpose()));
  if (eig.info() != Eigen::Success) throw Error({.field = field, .rule = "covariance eigen-decomposition failed"});
  const Eigen::VectorXd lambda = eig.eigenvalues();
  const double scale = std::max(lambda.cwiseAbs().maxCoeff(), std::numeric_limits<double>::min());
  Eigen::VectorXd root(lambda.size()), inv(lambda.size());
  for (Eigen::Index i = 0; i < lambda.size(); ++i) {
    if (!std::isfinite(lambda[i]) || lambda[i] < -1e-9 * scale) {
      throw Error({.field = field, .value = std::to_string(lambda[i]), .rule = "covariance is not positive semi-definite"});
    }
    const bool zero = lambda[i] <= kRelativeZero * scale;
    root[i] = zero ? 0.0 : std::sqrt(lambda[i]);
    inv[i] = zero ? 0.0 : 1.0 / lambda[i];
  }
  const Eigen::MatrixXd& v = eig.eigenvectors();
  return {v * root.asDiagonal(), v * inv.asDiagonal() * v.transpose()};
}

}  // namespace

std::vector<Calibration> SampleCalibrations(const Calibration& c, int count, uint64_t seed) {
  if (!c.has_covariance()) throw Error({.field = "covariance", .rule = "the calibration has no covariance to draw from"});
  if (count < 1) throw Error({.field = "count", .value = std::to_string(count), .rule = "must be at least 1"});
  const Eigen::Index n = static_cast<Eigen::Index>(c.global_names.size());
  if (c.global_covariance.rows() != n || c.global_covariance.cols() != n) {
    throw Error({.field = "global_covariance", .rule = "must be square with one row per global parameter"});
  }
  const bool free_poses = c.rig_model == RigModel::kFreePoses;
  if (free_poses && (c.pose_covariance.size() != c.positions.size() ||
                     c.pose_global_covariance.size() != c.positions.size())) {
    throw Error({.field = "pose_covariance", .rule = "free poses need one covariance block per position"});
  }
  const PsdFactors global = FactorPsd(c.global_covariance, "global_covariance");
  // Each pose given the global parameters: mean C_jg C_gg^+ (theta - theta_hat),
  // covariance C_jj - C_jg C_gg^+ C_gj (a Schur complement).
  std::vector<Eigen::Matrix<double, 6, Eigen::Dynamic>> gain;
  std::vector<Eigen::MatrixXd> conditional_sqrt;
  if (free_poses) {
    for (size_t j = 0; j < c.positions.size(); ++j) {
      if (!c.positions[j].used) {
        gain.emplace_back(Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, n));
        conditional_sqrt.emplace_back(Eigen::MatrixXd::Zero(6, 6));
        continue;
      }
      const auto& cross = c.pose_global_covariance[j];
      if (cross.cols() != n) throw Error({.field = "pose_global_covariance", .rule = "must be 6 x n_global"});
      gain.emplace_back(cross * global.pinv);
      const Eigen::MatrixXd conditional = c.pose_covariance[j] - gain.back() * cross.transpose();
      conditional_sqrt.push_back(FactorPsd(conditional, "pose_covariance[" + std::to_string(j) + "]").sqrt);
    }
  }
  acquisition::PortableNormal normal(seed);
  const Eigen::VectorXd mean = c.GlobalParameters();
  std::vector<Calibration> out;
  for (int draw = 0; draw < count; ++draw) {
    Eigen::VectorXd z(n);
    for (Eigen::Index i = 0; i < n; ++i) z[i] = normal.Normal();
    const Eigen::VectorXd delta = global.sqrt * z;
    std::vector<Eigen::Matrix<double, 6, 1>> pose_delta;
    if (free_poses) {
      for (size_t j = 0; j < c.positions.size(); ++j) {
        Eigen::Matrix<double, 6, 1> w;
        for (int k = 0; k < 6; ++k) w[k] = normal.Normal();
        pose_delta.push_back(gain[j] * delta + conditional_sqrt[j] * w);
      }
    }
    out.push_back(WithParameters(c, mean + delta, pose_delta));
  }
  return out;
}

namespace {

using io::YamlMatrix;
using io::YamlNumber;

void Line(std::ostringstream& out, const std::string& indent, const std::string& key, double x) {
  if (std::isfinite(x)) out << indent << key << ": " << YamlNumber(x) << "\n";
}

std::string Quoted(const std::string& s) {
  std::string q = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') q += '\\';
    q += ch == '\n' ? ' ' : ch;
  }
  return q + "\"";
}

double OptionalNumber(const io::YamlMap& m, const std::string& key, double lo, double hi) {
  return m.Has(key) ? m.Number(key, lo, hi) : std::numeric_limits<double>::quiet_NaN();
}

constexpr double kMaxPixels = 1e6;

}  // namespace

std::string FormatCalibrationYaml(const Calibration& c) {
  std::ostringstream out;
  out << "%YAML 1.2\n---\n";
  out << "format: nfp-calibration\nformat_version: " << kCalibrationFormatVersion << "\n";
  out << "lens_model: " << LensModelName(c.lens_model) << "\nrig_model: " << RigModelName(c.rig_model) << "\n";
  out << "choice: " << Quoted(c.choice) << "\n";
  out << "image_width: " << c.camera.width_px << "\nimage_height: " << c.camera.height_px << "\n";
  const auto k = c.camera.camera_matrix();
  out << "camera_matrix: " << YamlMatrix(3, 3, k.data()) << "\n";
  out << "distortion_coefficients: " << YamlMatrix(1, acquisition::kDistortionCoefficients, c.camera.distortion.data())
      << "\n";
  out << "nominal_gantry:\n";
  Line(out, "  ", "arm_length_m", c.nominal_gantry.arm_length_m);
  out << "  center_in_luminaire_m: " << YamlMatrix(3, 1, c.nominal_gantry.center_in_luminaire_m.data()) << "\n";
  if (c.rig_model == RigModel::kParametricGantry) {
    Calibration copy = c;
    out << "gantry:\n";
    for (const char* name : kGantryNames) Line(out, "  ", name, *GlobalSlot(copy, name));
  }
  out << "residuals:\n";
  out << "  observations: " << c.observations << "\n  degrees_of_freedom: " << c.degrees_of_freedom << "\n";
  Line(out, "  ", "rms_px", c.residual_rms_px);
  Line(out, "  ", "sigma_px", c.residual_sigma_px);
  Line(out, "  ", "projection_sigma_px", c.projection_sigma_px);
  Line(out, "  ", "ray_sigma_mm", c.ray_sigma_mm);
  const Eigen::Index n = static_cast<Eigen::Index>(c.global_names.size());
  if (n > 0) {
    out << "global_parameters:\n  names: [";
    for (size_t i = 0; i < c.global_names.size(); ++i) out << (i ? ", " : "") << c.global_names[i];
    out << "]\n";
    const Eigen::VectorXd values = c.GlobalParameters();
    out << "  values: " << YamlMatrix(1, static_cast<int>(n), values.data()) << "\n";
    if (c.has_covariance()) {
      const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> cov = c.global_covariance;
      out << "  covariance: " << YamlMatrix(static_cast<int>(n), static_cast<int>(n), cov.data()) << "\n";
    }
  }
  out << "positions:" << (c.positions.empty() ? " []" : "") << "\n";
  const bool pose_blocks = c.has_covariance() && c.rig_model == RigModel::kFreePoses &&
                           c.pose_covariance.size() == c.positions.size();
  for (size_t i = 0; i < c.positions.size(); ++i) {
    const PositionCalibration& p = c.positions[i];
    out << "  - index: " << p.index << "\n";
    out << "    latitude_deg: " << YamlNumber(p.nominal_angles.latitude_deg) << "\n";
    out << "    longitude_deg: " << YamlNumber(p.nominal_angles.longitude_deg) << "\n";
    out << "    used: " << (p.used ? "true" : "false") << "\n";
    if (p.predicted) out << "    predicted: true\n";
    if (!p.reason.empty()) out << "    reason: " << Quoted(p.reason) << "\n";
    out << "    corners: " << p.corners << "\n";
    Line(out, "    ", "rms_px", p.rms_px);
    if (!p.used) continue;
    const Eigen::Vector3d r = p.camera_from_luminaire.rvec();
    out << "    rvec: " << YamlMatrix(3, 1, r.data()) << "\n";
    out << "    tvec: " << YamlMatrix(3, 1, p.camera_from_luminaire.translation.data()) << "\n";
    if (pose_blocks) {
      const Eigen::Matrix<double, 6, 6, Eigen::RowMajor> cov = c.pose_covariance[i];
      const Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::RowMajor> cross = c.pose_global_covariance[i];
      out << "    covariance: " << YamlMatrix(6, 6, cov.data()) << "\n";
      out << "    global_covariance: " << YamlMatrix(6, static_cast<int>(n), cross.data()) << "\n";
    }
  }
  out << "ladder:" << (c.ladder.empty() ? " []" : "") << "\n";
  for (const ModelScore& s : c.ladder) {
    out << "  - {lens: " << LensModelName(s.lens) << ", rig: " << RigModelName(s.rig) << ", parameters: " << s.parameters;
    for (const auto& [key, x] : {std::pair<const char*, double>{"train_rms_px", s.train_rms_px},
                                 {"holdout_rms_px", s.holdout_rms_px},
                                 {"max_significance", s.max_significance},
                                 {"seconds", s.seconds}}) {
      if (std::isfinite(x)) out << ", " << key << ": " << YamlNumber(x);
    }
    out << ", monotonic: " << (s.monotonic ? "true" : "false") << ", accepted: " << (s.accepted ? "true" : "false")
        << ", verdict: " << Quoted(s.verdict) << "}\n";
  }
  return out.str();
}

void WriteCalibrationYaml(const std::filesystem::path& path, const Calibration& c) {
  WriteFileAtomic(path, FormatCalibrationYaml(c));
}

Calibration ReadCalibrationYaml(const std::filesystem::path& path) {
  const io::YamlMap root = io::YamlMap::LoadFile(path);
  root.Choice("format", {"nfp-calibration"});
  root.Integer("format_version", kCalibrationFormatVersion, kCalibrationFormatVersion);
  Calibration c;
  try {
    c.lens_model = ParseLensModel(root.String("lens_model"));
    c.rig_model = ParseRigModel(root.String("rig_model"));
  } catch (const Error& e) {
    if (!e.info().file.empty()) throw;
    root.Fail(e.info().field, e.info().rule);
  }
  c.choice = root.String("choice", "");
  c.camera.width_px = root.Integer("image_width", 16, 16384);
  c.camera.height_px = root.Integer("image_height", 16, 16384);
  const std::vector<double> k = io::ReadYamlMatrix(root, "camera_matrix", 3, 3);
  if (k[1] != 0 || k[3] != 0 || k[6] != 0 || k[7] != 0 || k[8] != 1 || !(k[0] > 0) || !(k[4] > 0)) {
    root.Fail("camera_matrix", "must be [fx 0 cx; 0 fy cy; 0 0 1] with fx, fy > 0");
  }
  c.camera.fx = k[0];
  c.camera.cx = k[2];
  c.camera.fy = k[4];
  c.camera.cy = k[5];
  const std::vector<double> d =
      io::ReadYamlMatrix(root, "distortion_coefficients", 1, acquisition::kDistortionCoefficients);
  std::copy(d.begin(), d.end(), c.camera.distortion.begin());
  // As for the manifest's camera: a lens the reader accepts unprojects every pixel.
  try {
    c.camera.CheckInvertibleOverImage();
  } catch (const Error& e) {
    root.Fail("distortion_coefficients", "cannot be inverted over the image: " + e.info().value);
  }
  {
    const io::YamlMap g = root.Map("nominal_gantry");
    c.nominal_gantry.arm_length_m = g.Number("arm_length_m", 1e-3, 1e3);
    const std::vector<double> center = io::ReadYamlMatrix(g, "center_in_luminaire_m", 3, 1);
    c.nominal_gantry.center_in_luminaire_m = {center[0], center[1], center[2]};
  }
  if (c.rig_model == RigModel::kParametricGantry) {
    const io::YamlMap g = root.Map("gantry");
    for (const char* name : kGantryNames) *GlobalSlot(c, name) = g.Number(name, -1e3, 1e3);
  }
  {
    const io::YamlMap r = root.Map("residuals");
    c.observations = r.Integer("observations", 0, 1 << 30);
    c.degrees_of_freedom = r.Integer("degrees_of_freedom", -(1 << 30), 1 << 30);
    c.residual_rms_px = OptionalNumber(r, "rms_px", 0, kMaxPixels);
    c.residual_sigma_px = OptionalNumber(r, "sigma_px", 0, kMaxPixels);
    c.projection_sigma_px = OptionalNumber(r, "projection_sigma_px", 0, kMaxPixels);
    c.ray_sigma_mm = OptionalNumber(r, "ray_sigma_mm", 0, 1e9);
  }
  Eigen::Index n = 0;
  if (root.Has("global_parameters")) {
    const io::YamlMap g = root.Map("global_parameters");
    c.global_names = g.Strings("names");
    std::set<std::string> seen;
    for (const std::string& name : c.global_names) {
      if (!GlobalSlot(c, name)) g.Fail("names", "unknown parameter '" + name + "'");
      if (!seen.insert(name).second) g.Fail("names", "parameter '" + name + "' is listed twice");
    }
    n = static_cast<Eigen::Index>(c.global_names.size());
    // The values repeat camera_matrix, distortion_coefficients and gantry
    // (written with the same digits): a file where they differ is
    // inconsistent, and taking either would bypass the other's checks.
    const std::vector<double> values = io::ReadYamlMatrix(g, "values", 1, static_cast<int>(n));
    for (Eigen::Index i = 0; i < n; ++i) {
      const std::string& name = c.global_names[static_cast<size_t>(i)];
      const double stated = *GlobalSlot(c, name);
      if (values[static_cast<size_t>(i)] != stated) {
        g.Fail("values", "value " + std::to_string(i) + " (" + name + " = " + io::YamlNumber(values[static_cast<size_t>(i)]) +
                             ") disagrees with the file's " + name + " = " + io::YamlNumber(stated));
      }
    }
    if (g.Has("covariance")) {
      const std::vector<double> cov = io::ReadYamlMatrix(g, "covariance", static_cast<int>(n), static_cast<int>(n));
      c.global_covariance = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          cov.data(), n, n);
    }
    g.CheckAllKeysUsed();
  }
  for (const io::YamlMap& p : root.MapList("positions")) {
    PositionCalibration pc;
    pc.index = p.Integer("index", 0, 1 << 20);
    pc.nominal_angles = {p.Number("latitude_deg", -90, 90), p.Number("longitude_deg", -360, 720)};
    pc.used = p.Bool("used");
    pc.predicted = p.Bool("predicted", false);
    pc.reason = p.String("reason", "");
    pc.corners = p.Integer("corners", 0, 1 << 20);
    pc.rms_px = OptionalNumber(p, "rms_px", 0, kMaxPixels);
    Eigen::Matrix<double, 6, 6> cov = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, Eigen::Dynamic> cross = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, n);
    if (pc.used) {
      const std::vector<double> r = io::ReadYamlMatrix(p, "rvec", 3, 1);
      const std::vector<double> t = io::ReadYamlMatrix(p, "tvec", 3, 1);
      if (Eigen::Vector3d(r[0], r[1], r[2]).norm() > 2 * std::numbers::pi) p.Fail("rvec", "rotation angle must be at most 2 pi");
      pc.camera_from_luminaire = acquisition::Pose::FromRvecTvec({r[0], r[1], r[2]}, {t[0], t[1], t[2]});
      if (p.Has("covariance")) {
        const std::vector<double> v = io::ReadYamlMatrix(p, "covariance", 6, 6);
        cov = Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(v.data());
        const std::vector<double> x = io::ReadYamlMatrix(p, "global_covariance", 6, static_cast<int>(n));
        cross = Eigen::Map<const Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::RowMajor>>(x.data(), 6, n);
      }
    }
    c.pose_covariance.push_back(cov);
    c.pose_global_covariance.push_back(cross);
    c.positions.push_back(pc);
    p.CheckAllKeysUsed();
  }
  if (c.rig_model == RigModel::kParametricGantry || !c.has_covariance()) {
    c.pose_covariance.clear();
    c.pose_global_covariance.clear();
  }
  if (c.rig_model == RigModel::kParametricGantry) {
    const std::vector<acquisition::Pose> poses = GantryPoses(c);
    for (size_t i = 0; i < c.positions.size(); ++i) {
      if (c.positions[i].used) c.positions[i].camera_from_luminaire = poses[i];
    }
  }
  for (const io::YamlMap& s : root.MapList("ladder")) {
    ModelScore m;
    try {
      m.lens = ParseLensModel(s.String("lens"));
      m.rig = ParseRigModel(s.String("rig"));
    } catch (const Error& e) {
      if (!e.info().file.empty()) throw;
      s.Fail(e.info().field, e.info().rule);
    }
    m.parameters = s.Integer("parameters", 0, 1 << 20);
    m.train_rms_px = OptionalNumber(s, "train_rms_px", 0, kMaxPixels);
    m.holdout_rms_px = OptionalNumber(s, "holdout_rms_px", 0, kMaxPixels);
    m.max_significance = OptionalNumber(s, "max_significance", 0, 1e300);
    m.seconds = OptionalNumber(s, "seconds", 0, 1e9);
    m.monotonic = s.Bool("monotonic");
    m.accepted = s.Bool("accepted");
    m.verdict = s.String("verdict", "");
    c.ladder.push_back(m);
    s.CheckAllKeysUsed();
  }
  root.CheckAllKeysUsed();
  return c;
}

}  // namespace nfp::calibration
