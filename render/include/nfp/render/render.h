// Perspective views of a luminaire from its light field, and pictures of them.
//
// A view is what a camera sees of the luminaire's reference patch(es): for
// each pixel the ray through it (CameraIntrinsics::Unproject, OpenCV's pixel
// convention: integer coordinates are pixel centres) is intersected with each
// patch rectangle; where it meets the front of a patch (the ray travels
// against N, so the light it carries leaves the patch along d = -ray with
// d . N > 0) at (u, v), the pixel is the radiance L(u, v, kappa(d), lambda(d))
// by point evaluation, of a compressed field (CompressedLightField::EvalBatch)
// or of a dense one (truth) with the same interpolation rule, so the two can
// be compared pixel by pixel. Rays that meet no patch front show the
// background. Patch backs are transparent: a closed set of patches is seen
// from outside through its nearest front face.
//
// Pictures: 8-bit sRGB PNG through a shared exposure, float EXR as is, and
// the paper's Figure-6 style comparison (truth | compressed | false-colour
// |difference|). The command line is `nfp render` (cli/render_command.cc).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "nfp/acquisition/camera.h"
#include "nfp/codec/codec.h"
#include "nfp/codec/slice.h"
#include "nfp/core/grid.h"
#include "nfp/core/patch.h"

namespace nfp::render {

using acquisition::CameraIntrinsics;
using acquisition::Pose;

struct RenderOptions {
  codec::Interpolation interpolation = codec::Interpolation::kQuadrilinear;
  // n x n sub-pixel rays on a regular grid, averaged (1: the pixel centre), in [1, 16].
  int samples_per_axis = 1;
  // Radiance of rays that meet no patch front, per channel.
  std::array<float, kMaxChannels> background = {0.0f, 0.0f, 0.0f, 0.0f};
  int threads = 0;  // 0: std::thread::hardware_concurrency()
  // A compressed field is evaluated through its dense decode
  // (CompressedLightField::Decode, once per call), 16 array loads a
  // quadrilinear ray instead of 16 tree walks, when the decode takes at most
  // this many bytes and has no more samples than the view has ray
  // evaluations (DecodePays). The values are the tree's within float
  // rounding. 0: always walk the tree. 256 MiB: a 64^4 RGB grid's decode is
  // 192 MiB, larger grids are walked.
  uint64_t max_decode_bytes = uint64_t{256} << 20;

  // Throws nfp::Error naming the field out of range.
  void Validate() const;
};

// Whether RenderView with `options` decodes `field` for a view of `rays`
// rays (pixels times samples_per_axis^2): its decode fits
// options.max_decode_bytes and costs no more than the walks it replaces.
bool DecodePays(const codec::CompressedLightField& field, int64_t rays, const RenderOptions& options);

// One patch and its light field: exactly one of `compressed` and `dense` is
// set. The pointers are not owned and must outlive the render. A caller that
// renders one compressed field many times (the viewer) decodes it once and
// passes the decode as `dense`: the same pixels as RenderView's own decode.
struct PatchField {
  const Patch* patch = nullptr;
  const codec::CompressedLightField* compressed = nullptr;
  const LightField* dense = nullptr;
};

// A rendered view: radiance (units of L) interleaved per pixel, rows top to
// bottom, and per pixel the fraction of its sub-pixel rays that met a patch
// front (0: background only).
struct View {
  codec::Image radiance;
  std::vector<float> coverage;  // width * height, in [0, 1]
  int width() const { return radiance.width; }
  int height() const { return radiance.height; }
  int channels() const { return radiance.channels; }
};

// Where a ray meets a patch. `front` is false for a hit on the back (the ray
// travels along N) or a miss; then the other fields are meaningless.
struct PatchHit {
  bool hit = false;    // within the rectangle, in front of the ray origin
  bool front = false;  // hit and the ray travels against N (d = -ray leaves the patch)
  double distance_m = 0.0;  // along the (unit) ray
  std::array<double, 4> q = {0, 0, 0, 0};  // (u, v, kappa, lambda), each in [0, 1]
};
// Intersects the ray origin + t * direction (luminaire frame, metres;
// direction unit) with `patch`. A ray in the patch plane misses.
PatchHit IntersectPatch(const Patch& patch, const Eigen::Vector3d& origin,
                        const Eigen::Vector3d& direction);

// Point evaluation of a dense field at q in [0, 1]^4 by the codec's rules
// (codec::EvalPoint, shared with the tree): kNearest takes the cell q falls
// in (1.0 in the last one), kQuadrilinear blends the 16 cells around q between cell centres
// (i + 1/2) / N, clamped at the border. Outside [0, 1]^4 it gives 0, for a
// NaN coordinate NaN. out has field.channels() values.
void EvalDense(const LightField& field, const std::array<double, 4>& q,
               codec::Interpolation interpolation, float* out);

// Renders the patches seen by `camera` at `camera_from_luminaire` (OpenCV's
// p_in_camera = R p_in_luminaire + t, metres). Every field must have the same
// channel count. Rows are shared among threads; the result does not depend
// on the thread count. Throws nfp::Error for invalid options, patches or
// camera (non-positive focal lengths, image sizes out of [1, 16384]), fields
// with different channel counts, or a lens model that cannot be inverted at
// a pixel.
View RenderView(std::span<const PatchField> fields, const CameraIntrinsics& camera,
                const Pose& camera_from_luminaire, const RenderOptions& options = {});

// One patch: the compressed field with its own patch (the .wlf carries it)...
View RenderLightFieldView(const codec::CompressedLightField& field, const CameraIntrinsics& camera,
                          const Pose& camera_from_luminaire, const RenderOptions& options = {});
// ... or a given patch.
View RenderLightFieldView(const codec::CompressedLightField& field, const Patch& patch,
                          const CameraIntrinsics& camera, const Pose& camera_from_luminaire,
                          const RenderOptions& options = {});
// The dense counterpart (e.g. the true light field), same rules.
View RenderLightFieldView(const LightField& field, const Patch& patch,
                          const CameraIntrinsics& camera, const Pose& camera_from_luminaire,
                          const RenderOptions& options = {});

// A pinhole camera (no distortion) at `from_m` looking at `at_m` (luminaire
// frame, metres) with image "up" towards `up` (any vector not parallel to the
// view direction), horizontal field of view `fov_deg` in (0, 180), square
// pixels, principal point at the image centre ((W - 1) / 2, (H - 1) / 2).
struct LookAtCamera {
  CameraIntrinsics intrinsics;
  Pose camera_from_luminaire;
};
// Throws nfp::Error naming the argument for coincident points, an up vector
// parallel to the view direction, a field of view or a size out of range.
LookAtCamera MakeLookAtCamera(const Eigen::Vector3d& from_m, const Eigen::Vector3d& at_m,
                              const Eigen::Vector3d& up, double fov_deg, int width_px,
                              int height_px);

// Command-line values. Throw nfp::Error naming `field` and the text.
// "X,Y,Z": three finite numbers.
Eigen::Vector3d ParseVector3(const std::string& text, const std::string& field);
// "WxH": two integers in [1, 16384].
std::array<int, 2> ParseImageSize(const std::string& text, const std::string& field);
// "rx,ry,rz,tx,ty,tz": OpenCV's rvec (radians, |rvec| <= 2 pi) and tvec
// (metres, within 1 km), camera_from_luminaire.
Pose ParseRvecTvec(const std::string& text, const std::string& field);

// A look-at camera for pictures of a patch: on a sphere about the patch
// centre, `distance_m` away (<= 0: three patch diagonals), `off_normal_deg`
// (in [0, 90)) from the normal, tilted towards T rotated by `azimuth_deg`
// about N; looking at the centre with the patch's v axis (B) up (N when B is
// near the view direction). Throws as MakeLookAtCamera.
LookAtCamera MakePatchCamera(const Patch& patch, double off_normal_deg, double azimuth_deg, double fov_deg,
                             int width_px, int height_px, double distance_m = 0.0);

// Reads camera intrinsics from a YAML file in either layout:
//   OpenCV's (truth/camera_poses.yaml, calibration.yaml): image_width,
//   image_height, camera_matrix {rows: 3, cols: 3, data} with no skew,
//   distortion_coefficients {data: 4, 5, 8 or 12 values, OpenCV order};
//   a `camera:` section as rig files and capture.yaml write it
//   (acquisition::ParseCameraIntrinsics).
// Throws nfp::Error with the file, line and field.
CameraIntrinsics ReadCameraIntrinsicsFile(const std::filesystem::path& path);

// ----------------------------------------------------------------- pictures

// Display luminance of pixel values: Y (Rec. 709 weights) for 3 or 4
// channels (the 4th ignored), the first channel otherwise.
double DisplayLuminance(const float* pixel, int channels);

// The exposure (a factor on radiance) that maps the `percentile` (in (0, 1])
// of the display luminance over covered pixels (coverage > 0) to 1.0, the
// top of the display range. 1 / max if the percentile is 0 but some pixel is
// positive; 1 when every covered pixel is 0 or nothing is covered.
double AutoExposure(const View& view, double percentile = 0.99);

// An 8-bit RGB picture, interleaved, rows top to bottom.
struct Rgb8Image {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgb;  // width * height * 3
};

// Radiance times `exposure`, clamped to [0, 1], through the sRGB transfer
// function (IEC 61966-2-1), rounded to 8 bits. 1 or 2 channels are shown grey
// (the first channel), 3 or 4 as RGB. Throws nfp::Error for a non-positive
// or non-finite exposure.
Rgb8Image ToneMap(const View& view, double exposure);

// A false-colour map (OpenCV's COLORMAP_INFERNO) of |Y(a) - Y(b)| per pixel
// (DisplayLuminance), scaled so that `scale` (units of L, > 0) is the top of
// the map; pixels covered by neither view are black. The views must have
// equal sizes and channel counts (else nfp::Error).
Rgb8Image FalseColourDifference(const View& a, const View& b, double scale);

// Writes an 8-bit sRGB PNG (OpenCV's encoder), atomically. Throws nfp::Error
// naming the file on failure.
void WritePng8(const std::filesystem::path& path, const Rgb8Image& image);

// Writes a view by extension: .png as ToneMap(view, exposure) (exposure 0:
// AutoExposure(view)); .exr as float radiance, exactly (io::WriteImage).
// Returns the exposure used (0 for EXR). Throws nfp::Error for another
// extension or a failed write.
double WriteView(const std::filesystem::path& path, const View& view, double exposure = 0.0);

struct ComparisonOptions {
  double exposure = 0.0;          // 0: AutoExposure of the truth view
  double percentile = 0.99;       // for the automatic exposure
  double difference_scale = 0.0;  // top of the false-colour map, units of L; 0: max |dY|
  int gap_px = 4;                 // black gap between the panels
  // Names the panels in their top-left corners ("truth", "compressed",
  // "|dY| <= scale units"), with OpenCV's Hershey font.
  bool labels = false;
  std::string units = "cd/m^2";   // for the difference label
};

// The paper's Figure 6 layout: truth | compressed | false-colour |dY|, the
// first two tone-mapped with one shared exposure.
struct Comparison {
  Rgb8Image picture;
  double exposure = 0.0;
  double difference_scale = 0.0;  // units of L at the top of the colour map
  double max_abs_difference = 0.0;  // max over pixels of |dY|, units of L
  double rms_difference = 0.0;      // RMS over covered pixels and channels, units of L
  double rms_truth = 0.0;           // RMS of the truth over the same pixels and channels
};
// Throws nfp::Error if the views differ in size or channels.
Comparison MakeComparison(const View& truth, const View& compressed,
                          const ComparisonOptions& options = {});

}  // namespace nfp::render
