// nfp render: a perspective view of a .wlf luminaire from any camera, and
// optionally the same view of a dense (true) light field beside it.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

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
  std::vector<std::string> inputs;
  std::string output;
  std::string from, at, up;
  double fov_deg = 40.0;
  std::string size = "640x480";
  std::string intrinsics, pose;
  double exposure = 0.0;
  double percentile = 0.99;
  std::string interp = "quadrilinear";
  int samples = 1;
  int threads = 0;
  std::vector<std::string> truth;
  bool no_labels = false;
};

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

LightField ReadTruth(const std::string& path) {
  const std::string ext = Lower(fs::path(path).extension().string());
  if (ext == ".npy") return io::ReadLightFieldNpy(path);
  if (ext == ".exr") return io::ReadLightFieldExr(path);
  throw Error({.file = path, .field = "--truth", .rule = "unknown light-field format: use .npy or .exr"});
}

int RunRender(const RenderArgs& a) {
  if (!a.truth.empty() && a.truth.size() != a.inputs.size()) {
    throw Error({.field = "--truth", .value = std::to_string(a.truth.size()) + " files",
                 .rule = "give one dense light field per .wlf input (" + std::to_string(a.inputs.size()) + "), in order"});
  }
  std::vector<codec::CompressedLightField> fields;
  for (const std::string& input : a.inputs) fields.push_back(codec::ReadWlf(input));
  const Patch& patch = fields.front().patch();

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
    const std::array<int, 2> size = render::ParseImageSize(a.size, "--size");
    // Defaults: the first patch seen head on (render::MakePatchCamera).
    const render::LookAtCamera base = render::MakePatchCamera(patch, 0.0, 0.0, a.fov_deg, size[0], size[1]);
    const Eigen::Vector3d base_from = base.camera_from_luminaire.Inverse().translation;
    const Eigen::Vector3d at = a.at.empty() ? patch.PointAt(0.5, 0.5) : render::ParseVector3(a.at, "--at");
    const Eigen::Vector3d from = a.from.empty() ? base_from : render::ParseVector3(a.from, "--from");
    const Eigen::Vector3d up = a.up.empty() ? patch.bitangent() : render::ParseVector3(a.up, "--up");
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

  std::vector<render::PatchField> sources;
  for (const codec::CompressedLightField& f : fields) sources.push_back({.patch = &f.patch(), .compressed = &f});
  const auto start = std::chrono::steady_clock::now();
  const render::View view = render::RenderView(sources, camera, camera_from_luminaire, options);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  double covered = 0.0;
  for (float c : view.coverage) covered += c;
  covered /= static_cast<double>(view.coverage.size());

  for (size_t i = 0; i < fields.size(); ++i) {
    const Patch& p = fields[i].patch();
    std::printf("render %s (%s, patch %s %.3g x %.3g m)\n", a.inputs[i].c_str(), fields[i].shape().ToString().c_str(),
                p.name.c_str(), p.width_m, p.height_m);
  }
  const Eigen::Vector3d eye = camera_from_luminaire.Inverse().translation;
  std::printf("  camera        %dx%d px, fx %.6g, fy %.6g, at %.4g,%.4g,%.4g m (luminaire frame)\n", camera.width_px,
              camera.height_px, camera.fx, camera.fy, eye.x(), eye.y(), eye.z());
  std::printf("  rendered      %.1f %% of the image shows a patch; %.3f s (%s, %d^2 rays per pixel)\n", 100.0 * covered,
              seconds, a.interp.c_str(), a.samples);
  const std::string& units = fields.front().units();

  if (a.truth.empty()) {
    const double exposure = render::WriteView(a.output, view, a.exposure);
    std::printf("  wrote         %s", a.output.c_str());
    if (exposure > 0) std::printf(" (8-bit sRGB, exposure %.6g per %s)", exposure, units.c_str());
    std::printf("\n");
    return 0;
  }
  // Beside dense fields (the true light fields of a simulated capture).
  if (Lower(fs::path(a.output).extension().string()) != ".png") {
    throw Error({.field = "-o", .value = a.output, .rule = "with --truth the output is the comparison picture: use .png"});
  }
  std::vector<LightField> truths;
  for (size_t i = 0; i < a.truth.size(); ++i) {
    truths.push_back(ReadTruth(a.truth[i]));
    if (truths.back().channels() != fields[i].channels()) {
      throw Error({.file = a.truth[i], .field = "--truth", .value = std::to_string(truths.back().channels()) + " channels",
                   .rule = "must have its .wlf file's channel count (" + std::to_string(fields[i].channels()) + ")"});
    }
  }
  std::vector<render::PatchField> dense;
  for (size_t i = 0; i < truths.size(); ++i) dense.push_back({.patch = &fields[i].patch(), .dense = &truths[i]});
  const render::View truth_view = render::RenderView(dense, camera, camera_from_luminaire, options);
  render::ComparisonOptions compare;
  compare.exposure = a.exposure;
  compare.percentile = a.percentile;
  compare.labels = !a.no_labels;
  compare.units = units;
  const render::Comparison cmp = render::MakeComparison(truth_view, view, compare);
  render::WritePng8(a.output, cmp.picture);
  std::printf("  comparison    %s: truth | compressed | |dY| (inferno, 0 to %.4g %s); exposure %.6g\n", a.output.c_str(),
              cmp.difference_scale, units.c_str(), cmp.exposure);
  std::printf("  difference    RMS %.4g %s over the patch pixels (%.4g of the truth's RMS), max |dY| %.4g\n",
              cmp.rms_difference, units.c_str(), cmp.rms_truth > 0 ? cmp.rms_difference / cmp.rms_truth : 0.0,
              cmp.max_abs_difference);
  return 0;
}

}  // namespace

void SetupRender(CLI::App& app, Run& run) {
  auto a = std::make_shared<RenderArgs>();
  app.add_option("inputs", a->inputs, "compressed light field(s) (.wlf), one per patch of the luminaire")
      ->required()->check(CLI::ExistingFile);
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
  app.add_option("--truth", a->truth,
                 "dense light field (.npy, .exr) to render beside the input, truth | compressed | |difference|; repeat it once per input")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->check(CLI::ExistingFile);
  app.add_flag("--no-labels", a->no_labels, "with --truth: leave the panel names out");
  app.add_option("--threads", a->threads, "threads (0: all cores)")->check(CLI::NonNegativeNumber);
  app.callback([&run, a] { run = [a] { return RunRender(*a); }; });
}

}  // namespace nfp::cli
