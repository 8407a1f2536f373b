// Arguments several commands share (capture_args.h).
#include "cli/capture_args.h"

#include <sstream>
#include <stdexcept>
#include <vector>

#include "nfp/acquisition/poses_yaml.h"
#include "nfp/core/error.h"

namespace nfp::cli {

std::pair<int, int> ParseShard(const std::string& text) {
  int k = -1, n = 0;
  char slash = 0;
  std::istringstream in(text);
  if (!(in >> k >> slash >> n) || slash != '/' || !in.eof() || n < 1 || k < 0 || k >= n) {
    throw Error({.field = "--shard", .value = text, .rule = "must be K/N with 0 <= K < N (e.g. 0/4)"});
  }
  return {k, n};
}

GridShape ParseGrid(const std::string& text) {
  std::vector<int> sizes;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    try {
      size_t used = 0;
      sizes.push_back(std::stoi(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw Error({.field = "--grid", .value = text, .rule = "must be N or Nu,Nv,Nk,Nl (powers of two)"});
    }
  }
  if (sizes.size() == 1) sizes.assign(4, sizes[0]);
  if (sizes.size() != 4) throw Error({.field = "--grid", .value = text, .rule = "must be N or Nu,Nv,Nk,Nl"});
  GridShape g{{sizes[0], sizes[1], sizes[2], sizes[3]}};
  ValidateGridShape(g, "--grid");
  return g;
}

calibration::Calibration LoadCalibration(const std::string& which, const acquisition::CaptureManifest& m) {
  std::vector<acquisition::GantryAngles> angles;
  for (const auto& p : m.positions) angles.push_back(p.nominal_angles);
  if (which == "truth") {
    const acquisition::CameraPosesRecord r = acquisition::ReadCameraPosesYaml(m.directory / "truth" / "camera_poses.yaml");
    if (r.true_camera_from_luminaire.size() != m.positions.size()) {
      throw Error({.file = (m.directory / "truth" / "camera_poses.yaml").string(), .field = "positions",
                   .rule = "must have one entry per capture position"});
    }
    return calibration::KnownCalibration(r.true_camera, r.true_camera_from_luminaire, angles);
  }
  if (which == "nominal") {
    std::vector<acquisition::Pose> poses;
    for (size_t i = 0; i < m.positions.size(); ++i) poses.push_back(m.NominalCameraFromLuminaire(i));
    return calibration::KnownCalibration(m.nominal_camera, poses, angles);
  }
  return calibration::ReadCalibrationYaml(which);
}

}  // namespace nfp::cli
