// nfp render: a perspective view of a .wlf luminaire from any camera, and
// optionally the same view of a dense (true) light field beside it.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "cli/commands.h"
#include "nfp/codec/wlf.h"
#include "nfp/core/error.h"
#include "nfp/io/exr_atlas.h"
#include "nfp/io/npy.h"
#include "nfp/render/render.h"

namespace nfp::cli {
namespace {

namespace fs = std::filesystem;

struct RenderArgs {
  std::string input, output;
  std::string from, at, up;
  double fov_deg = 40.0;
  std::string size = "640x480";
  std::string intrinsics, pose;
  double exposure = 0.0;
  double percentile = 0.99;
  std::string interp = "quadrilinear";
  int samples = 1;
  int threads = 0;
  std::string truth;
  bool no_labels = false;
};

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

int RunRender(const RenderArgs& a) {
  const codec::CompressedLightField field = codec::ReadWlf(a.input);
  const Patch& patch = field.patch();

  render::CameraIntrinsics camera;
  render::Pose camera_from_luminaire;
  const bool calibrated = !a.intrinsics.empty() || !a.pose.empty();
  if (calibrated) {
    if (a.intrinsics.empty() || a.pose.empty()) {
      throw Error({.field = a.pose.empty() ? "--pose" : "--intrinsics",
                   .rule = "--intrinsics and --pose go together (a camera file and rvec,tvec)"});
    }
    if (!a.from.empty() || !a.at.empty() || !a.up.empty()) {
      throw Error({.field = "--from/--at/--up", .rule = "give a look-at camera or --intrinsics with --pose, not both"});
    }
    camera = render::ReadCameraIntrinsicsFile(a.intrinsics);
    camera_from_luminaire = render::ParseRvecTvec(a.pose, "--pose");
  } else {
    // Defaults: look at the patch centre from along its normal, three patch
    // diagonals away, with the patch's v axis up.
    const Eigen::Vector3d centre = patch.PointAt(0.5, 0.5);
    const double diagonal_m = std::hypot(patch.width_m, patch.height_m);
    const Eigen::Vector3d at = a.at.empty() ? centre : render::ParseVector3(a.at, "--at");
    const Eigen::Vector3d from = a.from.empty() ? centre + 3.0 * diagonal_m * patch.normal : render::ParseVector3(a.from, "--from");
    const Eigen::Vector3d up = a.up.empty() ? patch.bitangent() : render::ParseVector3(a.up, "--up");
    const std::array<int, 2> size = render::ParseImageSize(a.size, "--size");
    const render::LookAtCamera look = render::MakeLookAtCamera(from, at, up, a.fov_deg, size[0], size[1]);
    camera = look.intrinsics;
    camera_from_luminaire = look.camera_from_luminaire;
  }

  render::RenderOptions options;
  if (a.interp == "nearest") options.interpolation = codec::Interpolation::kNearest;
  else if (a.interp == "quadrilinear") options.interpolation = codec::Interpolation::kQuadrilinear;
  else throw Error({.field = "--interp", .value = a.interp, .rule = "must be nearest or quadrilinear"});
  options.samples_per_axis = a.samples;
  options.threads = a.threads;

  const auto start = std::chrono::steady_clock::now();
  const render::View view = render::RenderLightFieldView(field, camera, camera_from_luminaire, options);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  double covered = 0.0;
  for (float c : view.coverage) covered += c;
  covered /= static_cast<double>(view.coverage.size());

  std::printf("render %s (%s, patch %s %.3g x %.3g m) -> %s\n", a.input.c_str(), field.shape().ToString().c_str(),
              patch.name.c_str(), patch.width_m, patch.height_m, a.output.c_str());
  std::printf("  camera        %dx%d px, fx %.6g, fy %.6g; luminaire at tvec %.4g,%.4g,%.4g m\n", camera.width_px,
              camera.height_px, camera.fx, camera.fy, camera_from_luminaire.translation.x(),
              camera_from_luminaire.translation.y(), camera_from_luminaire.translation.z());
  std::printf("  rendered      %.1f %% of the image shows the patch; %.3f s (%s, %d^2 rays per pixel)\n", 100.0 * covered,
              seconds, a.interp.c_str(), a.samples);

  if (a.truth.empty()) {
    const double exposure = render::WriteView(a.output, view, a.exposure);
    if (exposure > 0) std::printf("  exposure      %.6g per %s (sRGB, 8-bit)\n", exposure, field.units().c_str());
    return 0;
  }
  // Beside a dense field (the true light field of a simulated capture).
  const std::string ext = Lower(fs::path(a.truth).extension().string());
  LightField truth;
  if (ext == ".npy") truth = io::ReadLightFieldNpy(a.truth);
  else if (ext == ".exr") truth = io::ReadLightFieldExr(a.truth);
  else throw Error({.file = a.truth, .field = "--truth", .rule = "unknown light-field format: use .npy or .exr"});
  if (truth.channels() != field.channels()) {
    throw Error({.file = a.truth, .field = "--truth", .value = std::to_string(truth.channels()) + " channels",
                 .rule = "must have the .wlf file's channel count (" + std::to_string(field.channels()) + ")"});
  }
  if (Lower(fs::path(a.output).extension().string()) != ".png") {
    throw Error({.field = "-o", .value = a.output, .rule = "with --truth the output is the comparison picture: use .png"});
  }
  const render::View truth_view = render::RenderLightFieldView(truth, patch, camera, camera_from_luminaire, options);
  render::ComparisonOptions compare;
  compare.exposure = a.exposure;
  compare.percentile = a.percentile;
  compare.labels = !a.no_labels;
  compare.units = field.units();
  const render::Comparison cmp = render::MakeComparison(truth_view, view, compare);
  render::WritePng8(a.output, cmp.picture);
  std::printf("  comparison    truth | compressed | |dY| (inferno, 0 to %.4g %s); exposure %.6g\n", cmp.difference_scale,
              field.units().c_str(), cmp.exposure);
  std::printf("  difference    RMS %.4g %s over the patch pixels (%.4g of the truth's RMS), max |dY| %.4g\n",
              cmp.rms_difference, field.units().c_str(), cmp.rms_truth > 0 ? cmp.rms_difference / cmp.rms_truth : 0.0,
              cmp.max_abs_difference);
  return 0;
}

}  // namespace

void SetupRender(CLI::App& app, Run& run) {
  auto a = std::make_shared<RenderArgs>();
  app.add_option("input", a->input, "compressed light field (.wlf)")->required()->check(CLI::ExistingFile);
  app.add_option("-o,--output", a->output, "image: .png (8-bit sRGB) or .exr (float radiance)")->required();
  app.add_option("--from", a->from, "look-at camera position X,Y,Z (m, luminaire frame; default: along the patch normal)");
  app.add_option("--at", a->at, "look-at target X,Y,Z (m; default: the patch centre)");
  app.add_option("--up", a->up, "image up direction X,Y,Z (default: the patch's v axis)");
  app.add_option("--fov-deg", a->fov_deg, "horizontal field of view (degrees)")->capture_default_str();
  app.add_option("--size", a->size, "image size WxH (pixels)")->capture_default_str();
  app.add_option("--intrinsics", a->intrinsics,
                 "camera file instead of a look-at camera: calibration.yaml, truth/camera_poses.yaml or a file with a camera: section")
      ->check(CLI::ExistingFile);
  app.add_option("--pose", a->pose, "with --intrinsics: camera_from_luminaire as rx,ry,rz,tx,ty,tz (OpenCV rvec, tvec in m)");
  app.add_option("--exposure", a->exposure, "PNG: radiance that becomes white is 1/exposure (0: automatic)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  app.add_option("--percentile", a->percentile, "automatic exposure: this quantile of the patch's luminance is white")
      ->capture_default_str()->check(CLI::Range(1e-6, 1.0));
  app.add_option("--interp", a->interp, "point evaluation: nearest or quadrilinear")->capture_default_str();
  app.add_option("--samples", a->samples, "rays per pixel and axis (anti-aliasing)")->capture_default_str()->check(CLI::Range(1, 16));
  app.add_option("--truth", a->truth, "dense light field (.npy, .exr) to render beside it: truth | compressed | |difference|")
      ->check(CLI::ExistingFile);
  app.add_flag("--no-labels", a->no_labels, "with --truth: leave the panel names out");
  app.add_option("--threads", a->threads, "threads (0: all cores)")->check(CLI::NonNegativeNumber);
  app.callback([&run, a] { run = [a] { return RunRender(*a); }; });
}

}  // namespace nfp::cli
