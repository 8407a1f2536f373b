// The camera-parameters file of a capture: nominal and true intrinsics and the
// per-position camera_from_luminaire poses, in OpenCV's conventions, readable
// by cv::FileStorage and by plain YAML readers (yaml-cpp, PyYAML) alike.
//
// Layout: a "%YAML 1.2" header (cv::FileStorage recognises YAML by the
// "%YAML" prefix; OpenCV's own "%YAML:1.0" trips plain readers) and matrices
// as maps {rows, cols, dt: d, data: [...] row-major}, which cv::FileNode
// reads into a cv::Mat without the !!opencv-matrix tag (that tag is unknown to
// plain readers). Keys:
//   format: nfp-camera-poses, format_version: 1, image_width, image_height
//   camera_matrix (3x3), distortion_coefficients (1x12, OpenCV order k1 k2
//   p1 p2 k3 k4 k5 k6 s1 s2 s3 s4): the true values;
//   nominal_camera_matrix, nominal_distortion_coefficients: the nominal ones;
//   positions: a list of {index, latitude_deg, longitude_deg (nominal gantry
//   angles), rvec, tvec (true; 3x1, radians and metres: the camera from the
//   luminaire frame, p_in_camera = R(rvec) p_in_luminaire + tvec, as
//   cv::solvePnP returns), nominal_rvec, nominal_tvec}.
// Numbers are written in their shortest round-trip form (std::to_chars), so
// doubles read back exactly.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "nfp/acquisition/camera.h"
#include "nfp/acquisition/gantry.h"

namespace nfp::acquisition {

inline constexpr int kCameraPosesFormatVersion = 1;

struct CameraPosesRecord {
  CameraIntrinsics true_camera;
  CameraIntrinsics nominal_camera;
  std::vector<GantryAngles> angles;  // nominal, one per position
  std::vector<Pose> true_camera_from_luminaire;
  std::vector<Pose> nominal_camera_from_luminaire;
};

// The file's text. The three per-position vectors must have equal sizes (NFP_CHECK).
std::string FormatCameraPosesYaml(const CameraPosesRecord& record);
// Writes the file atomically (nfp::WriteFileAtomic). Throws nfp::Error on I/O failure.
void WriteCameraPosesYaml(const std::filesystem::path& path, const CameraPosesRecord& record);
// Reads a file written by WriteCameraPosesYaml with yaml-cpp (nfp::io::YamlMap):
// nfp::Error with file, line and column for a malformed file or wrong matrix sizes.
CameraPosesRecord ReadCameraPosesYaml(const std::filesystem::path& path);

}  // namespace nfp::acquisition
