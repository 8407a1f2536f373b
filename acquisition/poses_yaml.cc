#include "nfp/acquisition/poses_yaml.h"

#include <Eigen/Geometry>
#include <charconv>
#include <cmath>
#include <sstream>

#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/io/yaml.h"

namespace nfp::acquisition {
namespace {

using io::YamlNumber;

void WriteMatrix(std::ostringstream& out, const std::string& indent, const std::string& key, int rows, int cols,
                 const double* data) {
  out << indent << key << ": " << io::YamlMatrix(rows, cols, data) << "\n";
}

void WriteCamera(std::ostringstream& out, const std::string& prefix, const CameraIntrinsics& c) {
  const auto k = c.camera_matrix();
  WriteMatrix(out, "", prefix + "camera_matrix", 3, 3, k.data());
  WriteMatrix(out, "", prefix + "distortion_coefficients", 1, kDistortionCoefficients, c.distortion.data());
}

std::vector<double> ReadMatrix(const io::YamlMap& parent, const std::string& key, int rows, int cols) {
  return io::ReadYamlMatrix(parent, key, rows, cols);
}

CameraIntrinsics ReadCamera(const io::YamlMap& root, const std::string& prefix, int width, int height) {
  CameraIntrinsics c;
  c.width_px = width;
  c.height_px = height;
  const std::vector<double> k = ReadMatrix(root, prefix + "camera_matrix", 3, 3);
  if (k[1] != 0 || k[3] != 0 || k[6] != 0 || k[7] != 0 || k[8] != 1) {
    root.Fail(prefix + "camera_matrix", "must be [fx 0 cx; 0 fy cy; 0 0 1] (no skew)");
  }
  c.fx = k[0];
  c.cx = k[2];
  c.fy = k[4];
  c.cy = k[5];
  const std::vector<double> d = ReadMatrix(root, prefix + "distortion_coefficients", 1, kDistortionCoefficients);
  std::copy(d.begin(), d.end(), c.distortion.begin());
  return c;
}

Pose ReadPose(const io::YamlMap& m, const std::string& prefix) {
  const std::vector<double> r = ReadMatrix(m, prefix + "rvec", 3, 1);
  const std::vector<double> t = ReadMatrix(m, prefix + "tvec", 3, 1);
  return Pose::FromRvecTvec({r[0], r[1], r[2]}, {t[0], t[1], t[2]});
}

}  // namespace

std::string FormatCameraPosesYaml(const CameraPosesRecord& record) {
  NFP_CHECK_EQ(record.angles.size(), record.true_camera_from_luminaire.size());
  NFP_CHECK_EQ(record.angles.size(), record.nominal_camera_from_luminaire.size());
  std::ostringstream out;
  out << "%YAML 1.2\n---\n";
  out << "format: nfp-camera-poses\nformat_version: " << kCameraPosesFormatVersion << "\n";
  out << "image_width: " << record.true_camera.width_px << "\nimage_height: " << record.true_camera.height_px << "\n";
  WriteCamera(out, "", record.true_camera);
  WriteCamera(out, "nominal_", record.nominal_camera);
  out << "positions:\n";
  for (size_t i = 0; i < record.angles.size(); ++i) {
    out << "  - index: " << i << "\n";
    out << "    latitude_deg: " << YamlNumber(record.angles[i].latitude_deg) << "\n";
    out << "    longitude_deg: " << YamlNumber(record.angles[i].longitude_deg) << "\n";
    for (const auto& [prefix, pose] : {std::pair<std::string, const Pose*>{"", &record.true_camera_from_luminaire[i]},
                                       {"nominal_", &record.nominal_camera_from_luminaire[i]}}) {
      const Eigen::Vector3d r = pose->rvec();
      WriteMatrix(out, "    ", prefix + "rvec", 3, 1, r.data());
      WriteMatrix(out, "    ", prefix + "tvec", 3, 1, pose->translation.data());
    }
  }
  return out.str();
}

void WriteCameraPosesYaml(const std::filesystem::path& path, const CameraPosesRecord& record) {
  WriteFileAtomic(path, FormatCameraPosesYaml(record));
}

CameraPosesRecord ReadCameraPosesYaml(const std::filesystem::path& path) {
  const io::YamlMap root = io::YamlMap::LoadFile(path);
  root.Choice("format", {"nfp-camera-poses"});
  root.Integer("format_version", kCameraPosesFormatVersion, kCameraPosesFormatVersion);
  const int width = root.Integer("image_width", 0, 1 << 15);
  const int height = root.Integer("image_height", 0, 1 << 15);
  CameraPosesRecord record;
  record.true_camera = ReadCamera(root, "", width, height);
  record.nominal_camera = ReadCamera(root, "nominal_", width, height);
  const std::vector<io::YamlMap> positions = root.MapList("positions");
  for (size_t i = 0; i < positions.size(); ++i) {
    const io::YamlMap& p = positions[i];
    p.Integer("index", static_cast<int>(i), static_cast<int>(i));
    record.angles.push_back({p.Number("latitude_deg", -90, 90), p.Number("longitude_deg", -360, 720)});
    record.true_camera_from_luminaire.push_back(ReadPose(p, ""));
    record.nominal_camera_from_luminaire.push_back(ReadPose(p, "nominal_"));
  }
  root.CheckAllKeysUsed();
  return record;
}

}  // namespace nfp::acquisition
