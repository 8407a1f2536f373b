#include "nfp/acquisition/capture_manifest.h"

#include <cmath>
#include <functional>
#include <set>

#include "nfp/acquisition/capture.h"
#include "nfp/acquisition/rig.h"
#include "nfp/core/error.h"
#include "nfp/io/yaml.h"

namespace nfp::acquisition {
namespace {

namespace fs = std::filesystem;

constexpr double kMaxExposure_s = 3600;   // an hour: anything longer is a typo
constexpr double kMaxLength_m = 1e3;
constexpr int kMaxFramesPerPosition = 32;  // ExposureBracket's limit
constexpr int kMaxPositions = 100000;

constexpr size_t kMaxDarkFrames = 4096;
constexpr size_t kMaxResponsePoints = 65536;  // one per 16-bit code
constexpr double kMaxImageSide = 16384;

// A frame's file and exposure_s keys, the map's other keys left to the caller.
// A frame path must stay inside the capture directory and name a regular file.
CaptureFrame ReadFrameKeys(const io::YamlMap& m, const fs::path& dir) {
  CaptureFrame f;
  f.file = m.String("file");
  const fs::path rel(f.file);
  if (f.file.empty() || rel.is_absolute()) m.Fail("file", "must be a relative path inside the capture directory");
  for (const auto& part : rel) {
    if (part == "..") m.Fail("file", "must not leave the capture directory ('..')");
  }
  f.path = dir / rel;
  if (!fs::is_regular_file(f.path)) m.Fail("file", "no such file: " + f.path.string());
  f.exposure_s = m.Number("exposure_s", 1e-9, kMaxExposure_s);
  return f;
}

CaptureFrame ReadFrame(const io::YamlMap& m, const fs::path& dir) {
  CaptureFrame f = ReadFrameKeys(m, dir);
  m.CheckAllKeysUsed();
  return f;
}

Patch ReadManifestPatch(const io::YamlMap& m) {
  Patch p;
  p.name = m.String("name");
  if (p.name.empty()) m.Fail("name", "must not be empty");
  p.origin = m.Vector3("origin_m");
  p.tangent = m.Vector3("tangent");
  p.normal = m.Vector3("normal");
  p.width_m = m.Number("width_m", 1e-6, kMaxLength_m);
  p.height_m = m.Number("height_m", 1e-6, kMaxLength_m);
  if (p.origin.cwiseAbs().maxCoeff() > kMaxLength_m) m.Fail("origin_m", "must be within 1 km");
  // Written with 17 digits: unit and orthogonal to far better than this.
  constexpr double kFrameTolerance = 1e-6;
  if (std::abs(p.tangent.norm() - 1) > kFrameTolerance) m.Fail("tangent", "must be a unit vector");
  if (std::abs(p.normal.norm() - 1) > kFrameTolerance) m.Fail("normal", "must be a unit vector");
  if (std::abs(p.tangent.dot(p.normal)) > kFrameTolerance) m.Fail("tangent", "must be orthogonal to normal");
  p.tangent.normalize();
  p.normal = (p.normal - p.normal.dot(p.tangent) * p.tangent).normalized();
  ValidatePatch(p, m.path());
  m.CheckAllKeysUsed();
  return p;
}

// The photometric section (capture_manifest.h). `camera` bounds the
// reference's pixel rectangle (the nominal size is every frame's size).
PhotometricCalibrationFrames ReadPhotometric(const io::YamlMap& m, const fs::path& dir, const CameraIntrinsics& camera) {
  PhotometricCalibrationFrames p;
  if (m.Has("darks")) {
    const std::vector<io::YamlMap> darks = m.MapList("darks");
    if (darks.size() > kMaxDarkFrames) m.Fail("darks", "more than " + std::to_string(kMaxDarkFrames) + " frames");
    for (const io::YamlMap& f : darks) p.darks.push_back(ReadFrame(f, dir));
  }
  if (m.Has("flat")) {
    const io::YamlMap f = m.Map("flat");
    FlatFieldFrame flat;
    flat.frames_averaged = f.Integer("frames_averaged", 1, 1, 100000);
    flat.frame = ReadFrameKeys(f, dir);
    f.CheckAllKeysUsed();
    p.flat = flat;
  }
  if (m.Has("response")) {
    const io::YamlMap r = m.Map("response");
    ResponseCurve curve;
    curve.raw_dn = r.Numbers("raw_dn");
    curve.linear_dn = r.Numbers("linear_dn");
    if (curve.raw_dn.size() < 2 || curve.raw_dn.size() > kMaxResponsePoints) {
      r.Fail("raw_dn", "needs 2 to " + std::to_string(kMaxResponsePoints) + " points");
    }
    if (curve.linear_dn.size() != curve.raw_dn.size()) {
      r.Fail("linear_dn", "must have as many points as raw_dn (" + std::to_string(curve.raw_dn.size()) + ")");
    }
    for (size_t i = 1; i < curve.raw_dn.size(); ++i) {
      if (!(curve.raw_dn[i] > curve.raw_dn[i - 1])) r.Fail("raw_dn", "must be strictly ascending");
      if (!(curve.linear_dn[i] > curve.linear_dn[i - 1])) r.Fail("linear_dn", "must be strictly ascending (a response is monotonic)");
    }
    r.CheckAllKeysUsed();
    p.response = curve;
  }
  if (m.Has("reference")) {
    const io::YamlMap r = m.Map("reference");
    LuminanceReference ref;
    const std::vector<double> region = r.Numbers("region_px", 4);
    for (double v : region) {
      if (v != std::floor(v) || v < 0 || v > kMaxImageSide) r.Fail("region_px", "must be 4 whole numbers [x, y, width, height]");
    }
    ref.x_px = static_cast<int>(region[0]);
    ref.y_px = static_cast<int>(region[1]);
    ref.width_px = static_cast<int>(region[2]);
    ref.height_px = static_cast<int>(region[3]);
    if (ref.width_px < 1 || ref.height_px < 1 || ref.x_px + ref.width_px > camera.width_px ||
        ref.y_px + ref.height_px > camera.height_px) {
      r.Fail("region_px", "must be a non-empty rectangle inside the " + std::to_string(camera.width_px) + " x " +
                              std::to_string(camera.height_px) + " image");
    }
    ref.luminance_cd_m2 = r.Number("luminance_cd_m2", 1e-9, 1e9);
    ref.uncertainty_rel = r.Number("uncertainty_rel", 0, 1);
    ref.frame = ReadFrameKeys(r, dir);
    r.CheckAllKeysUsed();
    p.reference = ref;
  }
  p.responsivity_uncertainty_rel = m.Number("responsivity_uncertainty_rel", 0, 0, 1);
  m.CheckOwnKeysUsed();
  return p;
}

}  // namespace

Pose CaptureManifest::NominalCameraFromLuminaire(size_t i) const {
  NFP_CHECK_LT(i, positions.size());
  return acquisition::NominalCameraFromLuminaire(gantry, positions[i].nominal_angles);
}

const Patch& CaptureManifest::FindPatch(const std::string& name) const {
  std::string names;
  for (const Patch& p : patches) {
    if (p.name == name) return p;
    names += (names.empty() ? "" : ", ") + p.name;
  }
  throw Error({.file = (directory / "capture.yaml").string(), .field = "patches", .value = name,
               .rule = "no patch of that name (the capture has: " + names + ")"});
}

CaptureManifest ReadCaptureManifest(const fs::path& capture_dir) { return ReadCaptureManifest(capture_dir, nullptr); }

CaptureManifest ReadCaptureManifest(const fs::path& capture_dir, std::vector<Error>* problems) {
  if (!fs::is_directory(capture_dir)) {
    throw Error({.file = capture_dir.string(), .rule = "is not a capture directory (no such directory)"});
  }
  const fs::path file = capture_dir / "capture.yaml";
  if (!fs::is_regular_file(file)) throw Error({.file = file.string(), .rule = "missing: not a capture directory"});
  const io::YamlMap top = io::YamlMap::LoadFile(file);

  // Each section (and each list entry) is read on its own: without a problem
  // list the first error is thrown; with one it is recorded and reading goes
  // on with the next, so a check lists one problem per section at once.
  auto section = [problems](const std::function<void()>& read) {
    if (!problems) return read();
    try {
      read();
    } catch (const Error& e) {
      problems->push_back(e);
    }
  };

  CaptureManifest c;
  c.directory = fs::absolute(capture_dir);
  section([&] {
    if (top.String("format") != "nearfield-capture") top.Fail("format", "must be 'nearfield-capture'");
  });
  // A newer file is refused as a whole: its keys may mean what this build cannot know.
  c.format_version = top.Integer("format_version", 1, 1000);
  if (c.format_version < kOldestCaptureFormatVersion || c.format_version > kCaptureFormatVersion) {
    top.Fail("format_version", "this build reads versions " + std::to_string(kOldestCaptureFormatVersion) + " to " +
                                   std::to_string(kCaptureFormatVersion) +
                                   (c.format_version > kCaptureFormatVersion ? ": a newer nfp wrote it, use that one"
                                                                             : ""));
  }
  section([&] { c.simulated = top.Bool("simulated", false); });

  section([&] {
    const io::YamlMap rig = top.Map("rig");
    c.rig_name = rig.String("name", "");
    c.rig_type = rig.Choice("type", {"two_axis_gantry"});
    c.gantry.arm_length_m = rig.Number("arm_length_m", 1e-3, kMaxLength_m);
    c.gantry.center_in_luminaire_m = rig.Vector3("center_in_luminaire_m");
    if (c.gantry.center_in_luminaire_m.cwiseAbs().maxCoeff() > kMaxLength_m) {
      rig.Fail("center_in_luminaire_m", "must be within 1 km");
    }
    rig.CheckAllKeysUsed();
  });

  section([&] {
    const io::YamlMap camera = top.Map("camera");
    c.nominal_camera = ParseCameraIntrinsics(camera);
    camera.CheckAllKeysUsed();
  });

  section([&] {
    const io::YamlMap sensor = top.Map("sensor");
    c.sensor = ParseSensorModel(sensor);
    c.png_sample_shift = sensor.Integer("png_sample_shift", 0, 8);
    if (c.png_sample_shift != 16 - c.sensor.bit_depth) {
      sensor.Fail("png_sample_shift", "must be 16 - bit_depth = " + std::to_string(16 - c.sensor.bit_depth));
    }
    const std::vector<std::string> mono{"Y"}, rgb{"R", "G", "B"};
    c.channels = sensor.Strings("channels");
    if (c.channels != mono && c.channels != rgb) sensor.Fail("channels", "must be [Y] or [R, G, B]");
    const std::string frames = sensor.Choice("luminance_frames", {"png16_dn", "exr_float_dn"});
    c.luminance_format = frames == "png16_dn" ? PixelFormat::kPng16 : PixelFormat::kExrFloat;
    sensor.CheckAllKeysUsed();
  });

  section([&] {
    const io::YamlMap board = top.Map("board");
    c.board = ParseBoard(board);
    c.luminaire_from_board = ParsePose(board.Map("luminaire_from_board"));
    board.CheckAllKeysUsed();
  });

  std::vector<io::YamlMap> patches;
  section([&] {
    patches = top.MapList("patches");
    if (patches.empty()) top.Fail("patches", "a capture needs at least one reference patch");
  });
  for (const io::YamlMap& p : patches) {
    section([&] {
      Patch patch = ReadManifestPatch(p);
      for (const Patch& q : c.patches) {
        if (q.name == patch.name) p.Fail("name", "duplicate patch name '" + patch.name + "'");
      }
      c.patches.push_back(std::move(patch));
    });
  }

  std::vector<io::YamlMap> intrinsics;
  section([&] { intrinsics = top.MapList("intrinsics"); });
  for (const io::YamlMap& f : intrinsics) section([&] { c.intrinsics.push_back(ReadFrame(f, c.directory)); });

  std::vector<io::YamlMap> positions;
  section([&] {
    positions = top.MapList("positions");
    if (positions.empty()) top.Fail("positions", "a capture needs at least one gantry position");
    if (positions.size() > kMaxPositions) top.Fail("positions", "more than 100000 positions");
  });
  if (positions.size() > kMaxPositions) positions.clear();
  std::set<int> indices;
  for (const io::YamlMap& p : positions) {
    const size_t problems_before = problems ? problems->size() : 0;
    CapturePosition pos;
    section([&] {
      pos.index = p.Integer("index", 0, kMaxPositions - 1);
      if (!indices.insert(pos.index).second) p.Fail("index", "duplicate position index");
      pos.nominal_angles.latitude_deg = p.Number("latitude_deg", -90, 90);
      pos.nominal_angles.longitude_deg = p.Number("longitude_deg", -360, 720);
    });
    section([&] { pos.target = ReadFrame(p.Map("target"), c.directory); });
    std::vector<io::YamlMap> luminance;
    section([&] {
      luminance = p.MapList("luminance");
      if (luminance.empty()) p.Fail("luminance", "needs at least one lamp-on frame");
      if (luminance.size() > kMaxFramesPerPosition) p.Fail("luminance", "more than 32 frames");
    });
    if (luminance.size() > kMaxFramesPerPosition) luminance.clear();
    for (const io::YamlMap& f : luminance) section([&] { pos.luminance.push_back(ReadFrame(f, c.directory)); });
    section([&] {
      for (size_t e = 1; e < pos.luminance.size(); ++e) {
        if (!(pos.luminance[e].exposure_s > pos.luminance[e - 1].exposure_s)) {
          p.Fail("luminance", "exposures must be strictly ascending (a bracket)");
        }
      }
      p.CheckOwnKeysUsed();
    });
    if (!problems || problems->size() == problems_before) c.positions.push_back(std::move(pos));
  }
  if (top.Has("photometric")) {
    section([&] {
      if (c.format_version < 2) top.Fail("photometric", "needs format_version 2 (version 1 has no such section)");
      c.photometric = ReadPhotometric(top.Map("photometric"), c.directory, c.nominal_camera);
    });
  }
  section([&] { top.CheckOwnKeysUsed(); });
  return c;
}

}  // namespace nfp::acquisition
