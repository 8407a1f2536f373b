#include "nfp/acquisition/rig.h"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <regex>
#include <sstream>

#include "nfp/acquisition/poses_yaml.h"
#include "nfp/core/error.h"
#include "nfp/test_support/temp_path.h"

namespace nfp::acquisition {
namespace {

const std::filesystem::path kDefaultRig = std::filesystem::path(NFP_SIM_RIGS_DIR) / "default.yaml";

std::string ReadText(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The default rig with `from` replaced by `to` (which must occur once).
std::string DefaultWith(const std::string& from, const std::string& to) {
  std::string text = ReadText(kDefaultRig);
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  EXPECT_EQ(text.find(from, at + 1), std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

int LineOf(const std::string& text, const std::string& what) {
  const size_t at = text.find(what);
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
}

TEST(RigFile, DefaultRigParsesAndRealises) {
  const RigSpec rig = LoadRigSpec(kDefaultRig);
  EXPECT_EQ(rig.name, "default");
  EXPECT_EQ(rig.positions.layout, PositionLayout::kEqualArea);
  EXPECT_EQ(rig.camera.width_px, 640);
  EXPECT_EQ(rig.board.type(), BoardType::kCharuco);
  EXPECT_EQ(rig.exposures.luminance_s.size(), 3u);
  const RigRealisation r = RealiseRig(rig);
  ASSERT_GE(r.angles.size(), 60u);
  ASSERT_LE(r.angles.size(), 100u);
  for (const auto& a : r.angles) EXPECT_LE(a.latitude_deg, 0);
  // The whole board is in front of the camera and inside the image at nadir-most
  // positions (pinhole, no distortion: a visibility check, not a projection test).
  const Pose nadir = r.nominal_camera_from_luminaire[0];
  for (const auto& corner : rig.board.corners_in_board()) {
    const Eigen::Vector3d p = nadir * (rig.luminaire_from_board * corner);
    ASSERT_GT(p.z(), 0);
    const double u = rig.camera.fx * p.x() / p.z() + rig.camera.cx, v = rig.camera.fy * p.y() / p.z() + rig.camera.cy;
    EXPECT_GT(u, 0);
    EXPECT_LT(u, rig.camera.width_px - 1);
    EXPECT_GT(v, 0);
    EXPECT_LT(v, rig.camera.height_px - 1);
  }
  // The printed face (-z of the board) faces the camera below: board +z is luminaire +z.
  EXPECT_GT((rig.luminaire_from_board.rotation * Eigen::Vector3d::UnitZ()).z(), 0.99);
  // Same file, same draw.
  const RigRealisation again = RealiseRig(LoadRigSpec(kDefaultRig));
  for (size_t i = 0; i < r.angles.size(); ++i) {
    EXPECT_TRUE((again.true_camera_from_luminaire[i].translation.array() ==
                 r.true_camera_from_luminaire[i].translation.array())
                    .all());
  }
}

struct BadRig {
  const char* name;
  const char* from;
  const char* to;
  const char* field;  // expected in the error's field
};
class BadRigFile : public ::testing::TestWithParam<BadRig> {};

TEST_P(BadRigFile, IsAnErrorNamingLineAndColumn) {
  const BadRig c = GetParam();
  const std::string text = DefaultWith(c.from, c.to);
  try {
    ParseRigSpec(io::YamlMap::LoadString(text, "bad_rig.yaml"));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.info().file, "bad_rig.yaml");
    const std::string to = c.to;
    const std::string bad_line = to.substr(to.find('\n') == std::string::npos ? 0 : to.find('\n') + 1);
    EXPECT_EQ(e.info().line, LineOf(text, bad_line)) << e.what();
    EXPECT_GT(e.info().column, 0) << e.what();
    EXPECT_NE(e.info().field.find(c.field), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BadRigFile,
    ::testing::Values(BadRig{"UnknownTopLevelKey", "seed: 20260101", "seed: 20260101\nseeed: 1", "seeed"},
                      BadRig{"UnknownGantryKey", "arm_length_m: 1.0", "arm_length_m: 1.0\n  arm_lenght_m: 1.0", "arm_lenght_m"},
                      BadRig{"NaNArmLength", "arm_length_m: 1.0", "arm_length_m: .nan", "arm_length_m"},
                      BadRig{"NegativeArmLength", "arm_length_m: 1.0", "arm_length_m: -1.0", "arm_length_m"},
                      BadRig{"InfSigma", "jitter_deg: {mean: 0, sigma: 0.01}", "jitter_deg: {mean: 0, sigma: .inf}",
                             "sigma"},
                      BadRig{"NegativeSigma", "arm_length_error_m: {mean: 0, sigma: 0.002}",
                             "arm_length_error_m: {mean: 0, sigma: -0.002}", "sigma"},
                      BadRig{"UnknownDictionary", "dictionary: DICT_5X5_100", "dictionary: DICT_5X5_99", "dictionary"},
                      BadRig{"MarkerLargerThanSquare", "marker_length_m: 0.0375", "marker_length_m: 0.06",
                             "marker_length_m"},
                      BadRig{"UnknownHemisphere", "hemisphere: lower", "hemisphere: below", "hemisphere"},
                      BadRig{"WrongType", "count: 80", "count: many", "count"},
                      BadRig{"TooManyDistortionSigmas", "distortion_sigma: [0.01, 0.01, 0.0002, 0.0002]",
                             "distortion_sigma: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]", "distortion_sigma"},
                      BadRig{"UnknownCameraErrorKey", "focal_length_rel: {mean: 0, sigma: 0.005}",
                             "focal_length_rel: {mean: 0, sigma: 0.005}\n    skew_px: {sigma: 1}", "skew_px"}),
    [](const auto& p) { return std::string(p.param.name); });

TEST(TrueCamera, ZeroErrorsGiveNominalExactlyAndDrawsHaveTheStatedSpread) {
  const RigSpec rig = LoadRigSpec(kDefaultRig);
  const CameraIntrinsics same = DrawTrueCamera(rig.camera, CameraErrorModel{}, 5);
  EXPECT_EQ(same.fx, rig.camera.fx);
  EXPECT_EQ(same.cy, rig.camera.cy);
  EXPECT_EQ(same.distortion, rig.camera.distortion);
  CameraErrorModel model;
  model.focal_length_rel = {0.001, 0.005};
  model.principal_point_px = {0, 3};
  model.distortion_sigma = {0.01};
  constexpr int kDraws = 4000;
  constexpr double kStandardErrors = 5.0;  // fixed seeds: never flakes
  double sum = 0, sum2 = 0, sum_cx2 = 0;
  for (int s = 0; s < kDraws; ++s) {
    const CameraIntrinsics c = DrawTrueCamera(rig.camera, model, static_cast<uint64_t>(s));
    const double rel = c.fx / rig.camera.fx - 1;
    EXPECT_NEAR(c.fy / rig.camera.fy - 1, rel, 1e-12);  // one focal error for both axes
    sum += rel;
    sum2 += (rel - 0.001) * (rel - 0.001);
    sum_cx2 += (c.cx - rig.camera.cx) * (c.cx - rig.camera.cx);
    EXPECT_EQ(c.distortion[1], rig.camera.distortion[1]);  // no sigma: exact
  }
  EXPECT_NEAR(sum / kDraws, 0.001, kStandardErrors * 0.005 / std::sqrt(kDraws));
  EXPECT_NEAR(std::sqrt(sum2 / kDraws), 0.005, kStandardErrors * 0.005 / std::sqrt(2.0 * kDraws));
  EXPECT_NEAR(std::sqrt(sum_cx2 / kDraws), 3.0, kStandardErrors * 3.0 / std::sqrt(2.0 * kDraws));
  model.principal_point_px.sigma = -1;
  EXPECT_THROW(DrawTrueCamera(rig.camera, model, 0), Error);
}

TEST(RigFile, IntrinsicsViewsRespectTheirRanges) {
  const RigSpec rig = LoadRigSpec(kDefaultRig);
  const std::vector<Pose> views = IntrinsicsViewPoses(rig);
  ASSERT_EQ(static_cast<int>(views.size()), rig.intrinsics.views);
  const Eigen::Vector2d c = rig.board.pattern_center_m();
  double max_tilt = 0;
  for (const Pose& v : views) {
    const Eigen::Vector3d centre = v * Eigen::Vector3d(c.x(), c.y(), 0);
    EXPECT_GE(centre.norm(), rig.intrinsics.distance_min_m - 1e-12);
    EXPECT_LE(centre.norm(), rig.intrinsics.distance_max_m + 1e-12);
    const double tilt = std::acos(std::clamp(v.rotation.col(2).z(), -1.0, 1.0)) * 180 / std::numbers::pi;
    EXPECT_LE(tilt, rig.intrinsics.max_tilt_deg + 1e-9);
    max_tilt = std::max(max_tilt, tilt);
  }
  EXPECT_GT(max_tilt, 20);  // the sequence does tilt
}

CameraPosesRecord SampleRecord() {
  const RigSpec rig = LoadRigSpec(kDefaultRig);
  const RigRealisation r = RealiseRig(rig);
  CameraPosesRecord record;
  record.nominal_camera = rig.camera;
  record.true_camera = r.true_camera;
  record.true_camera.distortion[0] = -0.1234567890123;
  record.angles = r.angles;
  record.true_camera_from_luminaire = r.true_camera_from_luminaire;
  record.nominal_camera_from_luminaire = r.nominal_camera_from_luminaire;
  return record;
}

// Rodrigues round trip (Eigen's AngleAxis one way, OpenCV's or Eigen's back).
constexpr double kRoundTripTolerance = 1e-14;  // worst case, radians or metres

TEST(PosesYaml, OpenCVFileStorageReadsIt) {
  const CameraPosesRecord record = SampleRecord();
  const auto path = test_support::UniqueTempPath("nfp_camera_poses.yaml");
  WriteCameraPosesYaml(path, record);
  cv::FileStorage fs(path.string(), cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  cv::Mat k, d, k_nominal;
  fs["camera_matrix"] >> k;
  fs["distortion_coefficients"] >> d;
  fs["nominal_camera_matrix"] >> k_nominal;
  ASSERT_EQ(k.rows, 3);
  ASSERT_EQ(k.cols, 3);
  ASSERT_EQ(k.type(), CV_64F);
  EXPECT_EQ(k.at<double>(0, 0), record.true_camera.fx);
  EXPECT_EQ(k.at<double>(1, 2), record.true_camera.cy);
  EXPECT_EQ(k.at<double>(2, 2), 1.0);
  EXPECT_EQ(k_nominal.at<double>(0, 0), record.nominal_camera.fx);
  ASSERT_EQ(d.rows, 1);
  ASSERT_EQ(d.cols, kDistortionCoefficients);
  EXPECT_EQ(d.at<double>(0, 0), record.true_camera.distortion[0]);
  EXPECT_EQ(static_cast<int>(fs["image_width"]), record.true_camera.width_px);
  const cv::FileNode positions = fs["positions"];
  ASSERT_EQ(positions.size(), record.angles.size());
  for (size_t i = 0; i < record.angles.size(); ++i) {
    cv::Mat rvec, tvec, rotation;
    positions[static_cast<int>(i)]["rvec"] >> rvec;
    positions[static_cast<int>(i)]["tvec"] >> tvec;
    ASSERT_EQ(rvec.rows, 3);
    ASSERT_EQ(rvec.cols, 1);
    ASSERT_EQ(tvec.rows, 3);
    ASSERT_EQ(tvec.cols, 1);
    cv::Rodrigues(rvec, rotation);
    const Pose& pose = record.true_camera_from_luminaire[i];
    for (int r = 0; r < 3; ++r) {
      EXPECT_NEAR(tvec.at<double>(r), pose.translation[r], kRoundTripTolerance);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(rotation.at<double>(r, c), pose.rotation(r, c), kRoundTripTolerance);
    }
  }
  fs.release();
  std::filesystem::remove(path);
}

TEST(PosesYaml, PlainReaderRoundTrips) {
  const CameraPosesRecord record = SampleRecord();
  const auto path = test_support::UniqueTempPath("nfp_camera_poses_rt.yaml");
  WriteCameraPosesYaml(path, record);
  const CameraPosesRecord back = ReadCameraPosesYaml(path);
  EXPECT_EQ(back.true_camera.fx, record.true_camera.fx);
  EXPECT_EQ(back.true_camera.distortion, record.true_camera.distortion);
  EXPECT_EQ(back.nominal_camera.cx, record.nominal_camera.cx);
  ASSERT_EQ(back.angles.size(), record.angles.size());
  for (size_t i = 0; i < back.angles.size(); ++i) {
    EXPECT_EQ(back.angles[i].latitude_deg, record.angles[i].latitude_deg);
    EXPECT_NEAR((back.true_camera_from_luminaire[i].rotation - record.true_camera_from_luminaire[i].rotation).norm(),
                0, kRoundTripTolerance);
    EXPECT_EQ(back.nominal_camera_from_luminaire[i].translation, record.nominal_camera_from_luminaire[i].translation);
  }
  std::filesystem::remove(path);
}

// YAML 1.1 readers (PyYAML) read "1e-20" as a string; every exponent form
// must carry a decimal point.
TEST(PosesYaml, NumbersAreNumbersToYaml11Readers) {
  CameraPosesRecord record = SampleRecord();
  record.true_camera.distortion[4] = 1e-20;
  record.true_camera.distortion[5] = -3e21;
  record.true_camera_from_luminaire[0].translation.x() = 4e-7;
  const std::string text = FormatCameraPosesYaml(record);
  EXPECT_FALSE(std::regex_search(text, std::regex("[^.0-9][0-9]+[eE]"))) << text.substr(0, 800);
  EXPECT_NE(text.find("1.0e-20"), std::string::npos);
}

}  // namespace
}  // namespace nfp::acquisition
