// The viewer's requests: what the page asks the server for, parsed from the
// query of an HTTP request and checked before any work is done.
//
// A camera is given as `nfp render` takes it (--from, --at, --up, --fov-deg,
// --size), so that any frame the page shows can be rendered again with that
// command (request.h's CameraArgs prints the arguments).
#pragma once

#include <Eigen/Core>
#include <map>
#include <string>

#include "nfp/codec/codec.h"
#include "nfp/photometry/illuminance.h"
#include "nfp/render/render.h"

namespace nfp::viewer {

// Query parameters, as HTTP servers hand them over (httplib::Params).
using Params = std::multimap<std::string, std::string>;

// The largest view the server renders: 2048 px a side (4 Mpx, 48 MiB of RGB floats).
inline constexpr int kMaxViewSide_px = 2048;

struct CameraRequest {
  Eigen::Vector3d from_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d at_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  double fov_deg = 40.0;
  int width_px = 512;
  int height_px = 512;
};

// GET /api/frame: a view. level: -1 for the full tree, else in [0, levels].
struct FrameRequest {
  CameraRequest camera;
  int level = -1;
  codec::Interpolation interpolation = codec::Interpolation::kQuadrilinear;
  // codes=srgb: the frame as the 8-bit codes of render::ToneMap (what `nfp
  // render` writes to a PNG), codes=false: its luminance in false colour;
  // both at `exposure` (a frame a fifth the bytes of float radiance, which is
  // the default). exposure=auto: render::AutoExposure of this frame (a few ms
  // of a 512 x 512 one, so only frames that ask pay), sent in a header.
  enum class Codes { kFloat, kSrgb, kFalseColour };
  Codes codes = Codes::kFloat;
  bool auto_exposure = false;
  double exposure = 0.0;  // > 0 unless auto_exposure; needed with codes
};

// GET /api/pick: which patch, and where on it, pixel (x, y) of a view shows
// (OpenCV's convention: integer coordinates are pixel centres).
struct PickRequest {
  CameraRequest camera;
  double x_px = 0.0;
  double y_px = 0.0;
};

// GET /api/angular (the image of directions at point (u, v)) and
// GET /api/spatial (the image of the patch seen along (kappa, lambda)).
struct SliceRequest {
  int file = 0;
  double a = 0.5;  // u or kappa, in [0, 1]
  double b = 0.5;  // v or lambda, in [0, 1]
  int level = -1;
};

// GET /api/illuminance: the illuminance on a receiver plane, as `nfp
// illuminance` takes it: origin (a corner), unit axes u and v (receivers face
// u x v), size WxH metres, resolution NxM receivers (at most
// kMaxReceiverSide a side).
inline constexpr int kMaxReceiverSide = 256;
struct IlluminanceRequest {
  photometry::ReceiverPlane plane;
};

// Each throws nfp::Error naming the parameter (field "from", "size", ...)
// for a missing, malformed, out-of-range, repeated or unknown one.
FrameRequest ParseFrameRequest(const Params& params);
PickRequest ParsePickRequest(const Params& params);
// `first` and `second` name the slice's coordinates ("u", "v" or "kappa", "lambda").
SliceRequest ParseSliceRequest(const Params& params, const std::string& first, const std::string& second);

IlluminanceRequest ParseIlluminanceRequest(const Params& params);
// GET /api/wlf: file=N, the index of a file given to the server.
int ParseFileRequest(const Params& params);

// The `nfp illuminance` arguments for the same receivers: "--plane
// OX,OY,OZ,UX,UY,UZ,VX,VY,VZ --size WxH --resolution NxM", numbers as CameraArgs writes them.
std::string IlluminanceArgs(const photometry::ReceiverPlane& plane);

// The camera as render::MakeLookAtCamera builds it (throws as it does;
// defined in frame_render.cc, which the WebAssembly build shares).
render::LookAtCamera MakeCamera(const CameraRequest& camera);

// The `nfp render` arguments for the same view: "--from X,Y,Z --at ... --up
// ... --fov-deg F --size WxH", with every number written so that it reads
// back to the same double.
std::string CameraArgs(const CameraRequest& camera);

}  // namespace nfp::viewer
