#include "nfp/viewer/request.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <vector>

#include "nfp/core/error.h"

namespace nfp::viewer {
namespace {

[[noreturn]] void Bad(const std::string& field, const std::string& value, const std::string& rule) {
  throw Error({.field = field, .value = value, .rule = rule});
}

// Every key once, and none outside `known`.
void CheckKeys(const Params& params, const std::set<std::string>& known) {
  for (auto it = params.begin(); it != params.end(); it = params.upper_bound(it->first)) {
    if (!known.count(it->first)) Bad(it->first, it->second, "unknown parameter");
    if (params.count(it->first) > 1) Bad(it->first, it->second, "given more than once");
  }
}

const std::string* Find(const Params& params, const std::string& key) {
  const auto it = params.find(key);
  return it == params.end() ? nullptr : &it->second;
}

const std::string& Required(const Params& params, const std::string& key) {
  const std::string* value = Find(params, key);
  if (!value) Bad(key, "", "is required");
  return *value;
}

double Number(const std::string& text, const std::string& field) {
  errno = 0;
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(value)) {
    Bad(field, text, "must be a finite number");
  }
  return value;
}

int Integer(const std::string& text, const std::string& field, int lo, int hi) {
  const double value = Number(text, field);
  if (value != std::floor(value) || value < lo || value > hi) {
    Bad(field, text, "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return static_cast<int>(value);
}

double Unit(const Params& params, const std::string& key) {
  const double value = Number(Required(params, key), key);
  if (value < 0.0 || value > 1.0) Bad(key, Required(params, key), "must be in [0, 1]");
  return value;
}

int Level(const Params& params) {
  const std::string* text = Find(params, "level");
  if (!text || *text == "full") return -1;
  // The tree's depth is checked against the file when it is rendered.
  return Integer(*text, "level", 0, kMaxAxisLog2);
}

const std::set<std::string> kCameraKeys = {"from", "at", "up", "fov", "size"};

CameraRequest ParseCamera(const Params& params) {
  CameraRequest camera;
  camera.from_m = render::ParseVector3(Required(params, "from"), "from");
  camera.at_m = render::ParseVector3(Required(params, "at"), "at");
  camera.up = render::ParseVector3(Required(params, "up"), "up");
  camera.fov_deg = Number(Required(params, "fov"), "fov");
  const std::array<int, 2> size = render::ParseImageSize(Required(params, "size"), "size");
  if (size[0] > kMaxViewSide_px || size[1] > kMaxViewSide_px) {
    Bad("size", Required(params, "size"), "must be at most " + std::to_string(kMaxViewSide_px) + " px a side");
  }
  camera.width_px = size[0];
  camera.height_px = size[1];
  MakeCamera(camera);  // the geometry's own checks (fov range, coincident points, up)
  return camera;
}

std::set<std::string> With(std::set<std::string> keys, std::initializer_list<std::string> more) {
  keys.insert(more);
  return keys;
}

std::string Shortest(double x) {
  // 17 significant digits read back to the same double.
  char text[40];
  std::snprintf(text, sizeof text, "%.17g", x);
  return text;
}

std::string Vector(const Eigen::Vector3d& v) { return Shortest(v.x()) + "," + Shortest(v.y()) + "," + Shortest(v.z()); }

}  // namespace

FrameRequest ParseFrameRequest(const Params& params) {
  CheckKeys(params, With(kCameraKeys, {"level", "interp", "codes", "exposure"}));
  FrameRequest request;
  request.camera = ParseCamera(params);
  request.level = Level(params);
  if (const std::string* interp = Find(params, "interp")) {
    if (*interp == "nearest") request.interpolation = codec::Interpolation::kNearest;
    else if (*interp == "quadrilinear") request.interpolation = codec::Interpolation::kQuadrilinear;
    else Bad("interp", *interp, "must be nearest or quadrilinear");
  }
  if (const std::string* codes = Find(params, "codes")) {
    if (*codes == "srgb") request.codes = FrameRequest::Codes::kSrgb;
    else if (*codes == "false") request.codes = FrameRequest::Codes::kFalseColour;
    else Bad("codes", *codes, "must be srgb or false");
  }
  if (const std::string* e = Find(params, "exposure")) {
    request.auto_exposure = *e == "auto";
    if (!request.auto_exposure) {
      request.exposure = Number(*e, "exposure");
      if (!(request.exposure > 0.0)) Bad("exposure", *e, "must be auto or a positive number");
    }
  } else if (request.codes != FrameRequest::Codes::kFloat) {
    Bad("exposure", "", "is required with codes (auto or a positive number)");
  }
  return request;
}

PickRequest ParsePickRequest(const Params& params) {
  CheckKeys(params, With(kCameraKeys, {"x", "y"}));
  PickRequest request;
  request.camera = ParseCamera(params);
  request.x_px = Number(Required(params, "x"), "x");
  request.y_px = Number(Required(params, "y"), "y");
  return request;
}

SliceRequest ParseSliceRequest(const Params& params, const std::string& first, const std::string& second) {
  CheckKeys(params, {"file", first, second, "level"});
  SliceRequest request;
  request.file = Integer(Required(params, "file"), "file", 0, 1 << 20);
  request.a = Unit(params, first);
  request.b = Unit(params, second);
  request.level = Level(params);
  return request;
}

int ParseFileRequest(const Params& params) {
  CheckKeys(params, {"file"});
  return Integer(Required(params, "file"), "file", 0, 1 << 20);
}

IlluminanceRequest ParseIlluminanceRequest(const Params& params) {
  CheckKeys(params, {"origin", "u", "v", "size", "resolution"});
  IlluminanceRequest request;
  photometry::ReceiverPlane& plane = request.plane;
  plane.origin = render::ParseVector3(Required(params, "origin"), "origin");
  plane.u_axis = render::ParseVector3(Required(params, "u"), "u");
  plane.v_axis = render::ParseVector3(Required(params, "v"), "v");
  const std::string& size = Required(params, "size");
  const size_t x = size.find('x');
  if (x == std::string::npos) Bad("size", size, "must be WxH metres");
  plane.width_m = Number(size.substr(0, x), "size");
  plane.height_m = Number(size.substr(x + 1), "size");
  // Metres: a receiver plane a kilometre wide is a typo, not a room.
  constexpr double kMaxPlaneSide_m = 1000.0;
  if (!(plane.width_m > 0 && plane.height_m > 0 && plane.width_m <= kMaxPlaneSide_m && plane.height_m <= kMaxPlaneSide_m)) {
    Bad("size", size, "each side must be in (0, 1000] metres");
  }
  const std::string& resolution = Required(params, "resolution");
  const std::array<int, 2> n = render::ParseImageSize(resolution, "resolution");
  if (n[0] > kMaxReceiverSide || n[1] > kMaxReceiverSide) {
    Bad("resolution", resolution, "must be at most " + std::to_string(kMaxReceiverSide) + " receivers a side");
  }
  plane.nx = n[0];
  plane.ny = n[1];
  if (std::abs(plane.u_axis.norm() - 1) > 1e-9 || std::abs(plane.v_axis.norm() - 1) > 1e-9 ||
      std::abs(plane.u_axis.dot(plane.v_axis)) > 1e-9) {
    Bad("u", Required(params, "u"), "u and v must be orthogonal unit vectors");
  }
  plane.Validate("plane");
  return request;
}

std::string IlluminanceArgs(const photometry::ReceiverPlane& plane) {
  return "--plane " + Vector(plane.origin) + "," + Vector(plane.u_axis) + "," + Vector(plane.v_axis) + " --size " +
         Shortest(plane.width_m) + "x" + Shortest(plane.height_m) + " --resolution " + std::to_string(plane.nx) + "x" +
         std::to_string(plane.ny);
}

std::string CameraArgs(const CameraRequest& camera) {
  return "--from " + Vector(camera.from_m) + " --at " + Vector(camera.at_m) + " --up " + Vector(camera.up) +
         " --fov-deg " + Shortest(camera.fov_deg) + " --size " + std::to_string(camera.width_px) + "x" +
         std::to_string(camera.height_px);
}

}  // namespace nfp::viewer
