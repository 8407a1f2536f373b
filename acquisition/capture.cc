#include "nfp/acquisition/capture.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <system_error>

#include "nfp/acquisition/capture_manifest.h"
#include "nfp/acquisition/light_field.h"
#include "nfp/acquisition/poses_yaml.h"
#include "nfp/acquisition/render.h"
#include "nfp/acquisition/sensor.h"
#include "nfp/acquisition/tracer.h"
#include "nfp/core/atomic_file.h"
#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/io/image.h"
#include "nfp/io/npy.h"
#include "nfp/io/yaml.h"

namespace nfp::acquisition {
namespace {

namespace fs = std::filesystem;

// Seed streams of the simulation, apart from the rig's own (errors, views).
enum : uint64_t {
  kStreamPixelRays = 101,
  kStreamTargetRender = 102,
  kStreamLuminanceRender = 103,
  kStreamTargetNoise = 104,
  kStreamLuminanceNoise = 105,
  kStreamIntrinsicsRender = 106,
  kStreamIntrinsicsNoise = 107,
  kStreamTruth = 108,
  kStreamDefectMaps = 109,
  kStreamCalibrationNoise = 110,
};

uint64_t Seed(uint64_t rig_seed, uint64_t stream, uint64_t index) {
  Rng rng(rig_seed, stream, index);
  return rng.NextU64();
}

std::string Numbered(int i) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%04d", i);
  return buf;
}

// Radiance of the board lit by the room (Lambertian: L = rho E / pi), seen
// along a ray given in the board frame; `background` where the ray misses
// the printed face.
Eigen::Vector3d BoardRadiance(const CalibrationBoard& board, const Ray& ray_in_board, double illuminance_lx,
                              double background) {
  const Eigen::Vector3d& o = ray_in_board.origin;
  const Eigen::Vector3d& d = ray_in_board.direction;
  // The printed face is z = 0 and faces -z: the camera must be on that side.
  if (!(o.z() < 0.0 && d.z() > 0.0)) return Eigen::Vector3d::Constant(background);
  const double t = -o.z() / d.z();
  const Eigen::Vector3d p = o + t * d;
  const Eigen::Vector2d lo = board.board_min_m(), hi = board.board_max_m();
  if (p.x() < lo.x() || p.y() < lo.y() || p.x() >= hi.x() || p.y() >= hi.y()) {
    return Eigen::Vector3d::Constant(background);
  }
  return Eigen::Vector3d::Constant(board.Reflectance(p.x(), p.y()) * illuminance_lx / std::numbers::pi);
}

// The radiance the camera's channels see: luminance Y (1 plane) or R, G, B.
std::vector<std::vector<float>> ChannelPlanes(const RgbImage& radiance, bool rgb) {
  const size_t n = static_cast<size_t>(radiance.width) * radiance.height;
  std::vector<std::vector<float>> planes;
  if (rgb) {
    for (int c = 0; c < 3; ++c) planes.emplace_back(radiance.channel(c), radiance.channel(c) + n);
    return planes;
  }
  planes.emplace_back(n);
  for (size_t i = 0; i < n; ++i) {
    planes[0][i] =
        static_cast<float>(Luminance(radiance.channel(0)[i], radiance.channel(1)[i], radiance.channel(2)[i]));
  }
  return planes;
}

// Exposes each channel plane with `expose(plane, channel)` and interleaves the results.
template <typename Sample, typename Expose>
std::vector<Sample> ExposeChannels(const RgbImage& radiance, bool rgb, Expose&& expose) {
  const auto planes = ChannelPlanes(radiance, rgb);
  const size_t n = planes[0].size(), channels = planes.size();
  std::vector<Sample> out(n * channels);
  for (size_t c = 0; c < channels; ++c) {
    const auto values = expose(planes[c], c);
    for (size_t i = 0; i < n; ++i) out[i * channels + c] = values[i];
  }
  return out;
}

void EmitFrame(YAML::Emitter& out, const std::string& file, double exposure_s);

// The camera's defects (sensor_defects.h) for luminance-type frames; null: none.
struct Defects {
  const SensorDefects* defects = nullptr;
  const DefectMaps* maps = nullptr;
};

// Interleaved PNG samples: DN, left-justified.
std::vector<uint16_t> ExposeFrame(const RgbImage& radiance, bool rgb, const CameraIntrinsics& camera,
                                  const SensorModel& sensor, double exposure_s, uint64_t seed, Defects d = {}) {
  return ExposeChannels<uint16_t>(radiance, rgb, [&](const std::vector<float>& plane, size_t c) {
    std::vector<uint16_t> dn =
        d.defects ? ExposeToDnWithDefects(plane, camera, sensor, *d.defects, *d.maps, exposure_s, seed + 7919 * c)
                  : ExposeToDn(plane, radiance.width, radiance.height, camera, sensor, exposure_s, seed + 7919 * c);
    for (uint16_t& x : dn) x = ToPngSample(x, sensor.bit_depth);
    return dn;
  });
}

// The same as real-valued DN, for EXR frames.
std::vector<float> ExposeFrameFloat(const RgbImage& radiance, bool rgb, const CameraIntrinsics& camera,
                                    const SensorModel& sensor, double exposure_s, uint64_t seed, Defects d = {}) {
  return ExposeChannels<float>(radiance, rgb, [&](const std::vector<float>& plane, size_t c) {
    return d.defects ? ExposeToFloatWithDefects(plane, camera, sensor, *d.defects, *d.maps, exposure_s, seed + 7919 * c)
                     : ExposeToFloat(plane, radiance.width, radiance.height, camera, sensor, exposure_s, seed + 7919 * c);
  });
}

// Writes one luminance-type frame (lamp-on, dark, flat, reference) in the
// capture's luminance format.
void WriteLuminanceFrame(const fs::path& path, const RgbImage& radiance, const SimulateOptions& options,
                         const CameraIntrinsics& camera, const SensorModel& sensor, double exposure_s, uint64_t seed,
                         Defects d) {
  const int channels = options.rgb_frames ? 3 : 1;
  if (options.float_frames) {
    const std::vector<float> px = ExposeFrameFloat(radiance, options.rgb_frames, camera, sensor, exposure_s, seed, d);
    io::WriteImage(path, px.data(), radiance.width, radiance.height, channels, false);
  } else {
    const std::vector<uint16_t> px = ExposeFrame(radiance, options.rgb_frames, camera, sensor, exposure_s, seed, d);
    io::WritePng16(path, px.data(), radiance.width, radiance.height, channels);
  }
}

RgbImage UniformImage(int w, int h, double radiance) {
  return RgbImage{w, h, std::vector<float>(static_cast<size_t>(w) * h * 3, static_cast<float>(radiance))};
}

// The photometric calibration frames (sensor_defects.h's calibration_frames)
// and capture.yaml's photometric section naming them; the files only when
// `write` (shard 0). Each frame's noise seed depends on its index alone.
void EmitCalibrationFrames(YAML::Emitter& manifest, const RigSpec& rig, const SimulateOptions& options,
                           const CameraIntrinsics& camera, Defects d, const fs::path& partial, bool write,
                           int* frames_written) {
  const CalibrationFrameSpec& spec = rig.calibration_frames;
  const std::string ext = options.float_frames ? ".exr" : ".png";
  const int w = camera.width_px, h = camera.height_px;
  uint64_t frame = 0;
  auto frame_file = [&](const std::string& file, const RgbImage& radiance, double exposure_s, int averaged) {
    const uint64_t seed = Seed(rig.seed, kStreamCalibrationNoise, frame++);
    if (!write) return;
    fs::create_directories(partial / "calibration");
    if (averaged == 1) {
      WriteLuminanceFrame(partial / file, radiance, options, camera, rig.sensor, exposure_s, seed, d);
    } else {
      // The mean of `averaged` exposures, as a lab averages its flats (PNG: rounded to whole DN).
      const int channels = options.rgb_frames ? 3 : 1;
      std::vector<double> sum(static_cast<size_t>(w) * h * channels, 0.0);
      for (int k = 0; k < averaged; ++k) {
        const std::vector<float> px = ExposeFrameFloat(radiance, options.rgb_frames, camera, rig.sensor, exposure_s,
                                                       seed + 104729 * static_cast<uint64_t>(k), d);
        for (size_t i = 0; i < sum.size(); ++i) sum[i] += px[i];
      }
      const double top = std::ldexp(1.0, rig.sensor.bit_depth) - 1;
      if (options.float_frames) {
        std::vector<float> mean(sum.size());
        for (size_t i = 0; i < sum.size(); ++i) mean[i] = static_cast<float>(sum[i] / averaged);
        io::WriteImage(partial / file, mean.data(), w, h, channels, false);
      } else {
        std::vector<uint16_t> mean(sum.size());
        for (size_t i = 0; i < sum.size(); ++i) {
          mean[i] = ToPngSample(static_cast<uint16_t>(std::clamp(std::round(sum[i] / averaged), 0.0, top)),
                                rig.sensor.bit_depth);
        }
        io::WritePng16(partial / file, mean.data(), w, h, channels);
      }
    }
    ++*frames_written;
  };
  manifest << YAML::Key << "photometric" << YAML::Value << YAML::BeginMap;
  if (spec.darks_per_exposure > 0) {
    const std::vector<double>& exposures =
        spec.dark_exposures_s.empty() ? rig.exposures.luminance_s : spec.dark_exposures_s;
    manifest << YAML::Key << "darks" << YAML::Value << YAML::BeginSeq;
    const RgbImage black = UniformImage(w, h, 0.0);
    int index = 0;  // numbered as nfp import numbers them
    for (size_t e = 0; e < exposures.size(); ++e) {
      for (int k = 0; k < spec.darks_per_exposure; ++k) {
        const std::string file = "calibration/dark_" + Numbered(index++) + ext;
        frame_file(file, black, exposures[e], 1);
        EmitFrame(manifest, file, exposures[e]);
      }
    }
    manifest << YAML::EndSeq;
  }
  if (spec.flat_luminance_cd_m2 > 0) {
    const std::string file = "calibration/flat" + ext;
    frame_file(file, UniformImage(w, h, spec.flat_luminance_cd_m2), spec.flat_exposure_s, spec.flat_frames_averaged);
    manifest << YAML::Key << "flat" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "file"
             << YAML::Value << file << YAML::Key << "exposure_s" << YAML::Value << io::Shortest{spec.flat_exposure_s}
             << YAML::Key << "frames_averaged" << YAML::Value << spec.flat_frames_averaged << YAML::EndMap;
  }
  if (spec.response_curve) {
    // The true response, inverted: 257 points up to 1.25 x the top code (float
    // frames go beyond it); linear interpolation of this quadratic between
    // points 20 DN apart is exact to nonlinearity x 20^2 / (4 x top) < 0.01 DN.
    constexpr int kPoints = 257;
    const double top = std::ldexp(1.0, rig.sensor.bit_depth) - 1;
    manifest << YAML::Key << "response" << YAML::Value << YAML::BeginMap;
    std::vector<double> raw, linear;
    for (int k = 0; k < kPoints; ++k) {
      linear.push_back(1.25 * top * k / (kPoints - 1));
      raw.push_back(RawFromLinearDn(rig.defects, rig.sensor, linear.back()));
    }
    for (const auto& [key, values] : {std::pair{"raw_dn", &raw}, std::pair{"linear_dn", &linear}}) {
      manifest << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
      for (double v : *values) manifest << io::Shortest{v};
      manifest << YAML::EndSeq;
    }
    manifest << YAML::EndMap;
  }
  if (spec.reference_luminance_cd_m2 > 0) {
    const std::string file = "calibration/reference" + ext;
    const int size = std::min({spec.reference_size_px, w, h});
    const int x0 = (w - size) / 2, y0 = (h - size) / 2;
    RgbImage ref = UniformImage(w, h, 0.0);
    for (int c = 0; c < 3; ++c) {
      for (int y = y0; y < y0 + size; ++y) {
        for (int x = x0; x < x0 + size; ++x) ref.channel(c)[static_cast<size_t>(y) * w + x] = static_cast<float>(spec.reference_luminance_cd_m2);
      }
    }
    frame_file(file, ref, spec.reference_exposure_s, 1);
    // The region leaves out a 2 px rim: the patch's edge pixels see both sides of it.
    constexpr int kRim_px = 2;
    const int inner = std::max(1, size - 2 * kRim_px);
    const int xi = x0 + (size - inner) / 2, yi = y0 + (size - inner) / 2;
    manifest << YAML::Key << "reference" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "file"
             << YAML::Value << file << YAML::Key << "exposure_s" << YAML::Value
             << io::Shortest{spec.reference_exposure_s} << YAML::Key << "region_px" << YAML::Value << YAML::Flow
             << YAML::BeginSeq << xi << yi << inner << inner << YAML::EndSeq << YAML::Key << "luminance_cd_m2"
             << YAML::Value << io::Shortest{spec.reference_luminance_cd_m2} << YAML::Key << "uncertainty_rel"
             << YAML::Value << io::Shortest{spec.reference_uncertainty_rel} << YAML::EndMap;
  }
  if (spec.responsivity_uncertainty_rel > 0) {
    manifest << YAML::Key << "responsivity_uncertainty_rel" << YAML::Value
             << io::Shortest{spec.responsivity_uncertainty_rel};
  }
  manifest << YAML::EndMap;
}

void EmitVector(YAML::Emitter& out, const char* key, const Eigen::Vector3d& v) {
  out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq << io::Shortest{v.x()} << io::Shortest{v.y()}
      << io::Shortest{v.z()}
      << YAML::EndSeq;
}

void EmitBoard(YAML::Emitter& out, const RigSpec& rig) {
  const CalibrationBoard& b = rig.board;
  out << YAML::Key << "board" << YAML::Value << YAML::BeginMap;
  if (b.type() == BoardType::kChessboard) {
    out << YAML::Key << "type" << YAML::Value << "chessboard";
    out << YAML::Key << "inner_corners_x" << YAML::Value << b.inner_corners_x();
    out << YAML::Key << "inner_corners_y" << YAML::Value << b.inner_corners_y();
  } else {
    out << YAML::Key << "type" << YAML::Value << "charuco";
    out << YAML::Key << "squares_x" << YAML::Value << b.squares_x();
    out << YAML::Key << "squares_y" << YAML::Value << b.squares_y();
    out << YAML::Key << "marker_length_m" << YAML::Value << io::Shortest{b.marker_length_m()};
    out << YAML::Key << "dictionary" << YAML::Value << b.dictionary();
  }
  out << YAML::Key << "square_length_m" << YAML::Value << io::Shortest{b.square_length_m()};
  out << YAML::Key << "margin_m" << YAML::Value << io::Shortest{b.appearance().margin_m};
  out << YAML::Key << "luminaire_from_board" << YAML::Value << YAML::BeginMap;
  EmitVector(out, "rvec", rig.luminaire_from_board.rvec());
  EmitVector(out, "tvec_m", rig.luminaire_from_board.tvec());
  out << YAML::EndMap << YAML::EndMap;
}

void EmitPatch(YAML::Emitter& out, const Patch& p) {
  out << YAML::BeginMap;
  out << YAML::Key << "name" << YAML::Value << p.name;
  EmitVector(out, "origin_m", p.origin);
  EmitVector(out, "tangent", p.tangent);
  EmitVector(out, "normal", p.normal);
  out << YAML::Key << "width_m" << YAML::Value << io::Shortest{p.width_m};
  out << YAML::Key << "height_m" << YAML::Value << io::Shortest{p.height_m};
  out << YAML::EndMap;
}

// A shard's manifest is a capture.yaml: as large as the capture reader allows.
constexpr uint64_t kMaxShardManifestBytes = uint64_t{256} << 20;

void EmitFrame(YAML::Emitter& out, const std::string& file, double exposure_s) {
  out << YAML::Flow << YAML::BeginMap << YAML::Key << "file" << YAML::Value << file << YAML::Key << "exposure_s"
      << YAML::Value << io::Shortest{exposure_s} << YAML::EndMap;
}

std::string LuminanceFile(const std::string& dir, size_t exposure, bool float_frames) {
  return dir + "/luminance_" + std::to_string(exposure) + (float_frames ? ".exr" : ".png");
}

// One position's manifest entry: what it names does not depend on rendering,
// so every shard writes the same manifest.
void EmitPosition(YAML::Emitter& manifest, size_t i, const GantryAngles& angles, const std::string& dir,
                  const ExposureSpec& exposures, bool float_frames) {
  manifest << YAML::BeginMap;
  manifest << YAML::Key << "index" << YAML::Value << i;
  manifest << YAML::Key << "latitude_deg" << YAML::Value << io::Shortest{angles.latitude_deg};
  manifest << YAML::Key << "longitude_deg" << YAML::Value << io::Shortest{angles.longitude_deg};
  manifest << YAML::Key << "target" << YAML::Value;
  EmitFrame(manifest, dir + "/target.png", exposures.target_s);
  manifest << YAML::Key << "luminance" << YAML::Value << YAML::BeginSeq;
  for (size_t e = 0; e < exposures.luminance_s.size(); ++e) {
    EmitFrame(manifest, LuminanceFile(dir, e, float_frames), exposures.luminance_s[e]);
  }
  manifest << YAML::EndSeq << YAML::EndMap;
}

// Moves the finished capture into place and completes the summary.
SimulateSummary Finish(StagingDirectory& staging, uint64_t rays, double trace_seconds,
                       std::chrono::steady_clock::time_point start, SimulateSummary summary) {
  staging.Commit();
  summary.rays = rays;
  summary.trace_seconds = trace_seconds;
  summary.rays_per_second = trace_seconds > 0 ? double(summary.rays) / trace_seconds : 0.0;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace

void SimulateOptions::Validate() const {
  auto bad = [](const char* field, double v, const char* rule) {
    throw Error({.field = field, .value = std::to_string(v), .rule = rule});
  };
  if (luminance_subsamples_per_axis < 1 || luminance_subsamples_per_axis > 16) {
    bad("luminance_subsamples_per_axis", luminance_subsamples_per_axis, "must be in [1, 16]");
  }
  if (target_subsamples_per_axis < 1 || target_subsamples_per_axis > 16) {
    bad("target_subsamples_per_axis", target_subsamples_per_axis, "must be in [1, 16]");
  }
  if (!(room_illuminance_lx > 0.0) || !std::isfinite(room_illuminance_lx)) {
    bad("room_illuminance_lx", room_illuminance_lx, "must be finite and > 0");
  }
  if (!(background_luminance_cd_m2 >= 0.0) || !std::isfinite(background_luminance_cd_m2)) {
    bad("background_luminance_cd_m2", background_luminance_cd_m2, "must be finite and >= 0");
  }
  TruthOptions truth;
  truth.first_samples = truth_first_samples;
  truth.max_samples = truth_max_samples;
  truth.target_relative_noise = truth_target_noise;
  truth.Validate();
  ValidateGridShape(truth_grid, "truth_grid");
  if (shards < 1) bad("shards", shards, "must be >= 1");
  if (shard < 0 || shard >= shards) bad("shard", shard, "must be in [0, shards)");
}

SimulateSummary SimulateCapture(const RigSpec& rig, const Scene& scene, const fs::path& rig_file,
                                const fs::path& scene_file, const fs::path& output,
                                const SimulateOptions& options, const SimulateProgress& progress) {
  options.Validate();
  const auto start = std::chrono::steady_clock::now();
  if (fs::exists(output) && !(fs::is_directory(output) && fs::is_empty(output))) {
    throw Error({.file = output.string(), .rule = "already exists and is not an empty directory"});
  }
  StagingDirectory staging(output, "the capture");
  const fs::path& partial = staging.path();
  // A shard renders positions shard, shard + shards, ...; shard 0 also the
  // intrinsics views and truth/. Every shard writes the whole manifest.
  const bool sharded = options.shards > 1, first_shard = options.shard == 0;
  if (first_shard) fs::create_directories(partial / "intrinsics");
  if (first_shard) fs::create_directories(partial / "truth");

  SimulateSummary summary;
  const RigRealisation real = RealiseRig(rig);
  const CameraIntrinsics& camera = real.true_camera;
  const Tracer tracer(scene);
  const double illuminance = options.room_illuminance_lx;
  const double background = options.background_luminance_cd_m2;
  const PixelRays target_rays(camera, options.target_subsamples_per_axis, Seed(rig.seed, kStreamPixelRays, 0));
  const PixelRays luminance_rays(camera, options.luminance_subsamples_per_axis,
                                 Seed(rig.seed, kStreamPixelRays, 1));
  const Pose board_from_luminaire = rig.luminaire_from_board.Inverse();
  const int w = camera.width_px, h = camera.height_px;
  DefectMaps defect_maps;
  Defects defects;
  if (rig.defects.any()) {
    defect_maps = DrawDefectMaps(rig.defects, camera, Seed(rig.seed, kStreamDefectMaps, 0));
    defects = {&rig.defects, &defect_maps};
  }

  YAML::Emitter manifest;
  manifest << YAML::BeginMap;
  manifest << YAML::Key << "format" << YAML::Value << "nearfield-capture";
  // Version 1 unless the photometric section (version 2) is written: older readers still read it.
  const bool photometric = rig.calibration_frames.any();
  manifest << YAML::Key << "format_version" << YAML::Value << (photometric ? kCaptureFormatVersion : 1);
  manifest << YAML::Key << "simulated" << YAML::Value << true;
  manifest << YAML::Key << "rig" << YAML::Value << YAML::BeginMap;
  manifest << YAML::Key << "name" << YAML::Value << rig.name;
  manifest << YAML::Key << "type" << YAML::Value << "two_axis_gantry";
  manifest << YAML::Key << "arm_length_m" << YAML::Value << io::Shortest{rig.gantry.arm_length_m};
  EmitVector(manifest, "center_in_luminaire_m", rig.gantry.center_in_luminaire_m);
  manifest << YAML::EndMap;
  manifest << YAML::Key << "camera" << YAML::Value << YAML::BeginMap;
  EmitCameraIntrinsics(manifest, rig.camera);  // nominal: what the datasheet says
  manifest << YAML::EndMap;
  manifest << YAML::Key << "sensor" << YAML::Value << YAML::BeginMap;
  EmitSensorModel(manifest, rig.sensor);
  manifest << YAML::Key << "png_sample_shift" << YAML::Value << 16 - rig.sensor.bit_depth;
  manifest << YAML::Key << "channels" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  if (options.rgb_frames) manifest << "R" << "G" << "B";
  else manifest << "Y";
  manifest << YAML::EndSeq;
  manifest << YAML::Key << "luminance_frames" << YAML::Value << (options.float_frames ? "exr_float_dn" : "png16_dn");
  manifest << YAML::EndMap;
  EmitBoard(manifest, rig);
  manifest << YAML::Key << "patches" << YAML::Value << YAML::BeginSeq;
  for (const Patch& p : scene.patches) EmitPatch(manifest, p);
  manifest << YAML::EndSeq;

  // Intrinsics views: the board alone, before it is mounted.
  const std::vector<Pose> views = IntrinsicsViewPoses(rig);
  manifest << YAML::Key << "intrinsics" << YAML::Value << YAML::BeginSeq;
  for (size_t i = 0; i < views.size() && !first_shard; ++i) {
    EmitFrame(manifest, "intrinsics/view_" + Numbered(static_cast<int>(i)) + ".png", rig.exposures.target_s);
  }
  for (size_t i = 0; i < views.size() && first_shard; ++i) {
    const RgbImage img = RenderImage(
        target_rays, views[i],
        [&](const Ray& ray, Rng&) { return BoardRadiance(rig.board, ray, illuminance, background); },
        Seed(rig.seed, kStreamIntrinsicsRender, i), options.threads);
    const std::string file = "intrinsics/view_" + Numbered(static_cast<int>(i)) + ".png";
    const std::vector<uint16_t> px = ExposeFrame(img, false, camera, rig.sensor, rig.exposures.target_s,
                                                 Seed(rig.seed, kStreamIntrinsicsNoise, i));
    io::WritePng16(partial / file, px.data(), w, h, 1);
    EmitFrame(manifest, file, rig.exposures.target_s);
    ++summary.frames;
    if (progress) progress("intrinsics", static_cast<int64_t>(i + 1), static_cast<int64_t>(views.size()));
  }
  manifest << YAML::EndSeq;
  summary.intrinsics_views = static_cast<int>(views.size());

  // Gantry positions: the target frame, then the luminance bracket.
  std::atomic<uint64_t> rays{0};
  double trace_seconds = 0;
  manifest << YAML::Key << "positions" << YAML::Value << YAML::BeginSeq;
  const size_t n_positions = real.angles.size();
  for (size_t i = 0; i < n_positions; ++i) {
    const std::string dir = "positions/" + Numbered(static_cast<int>(i));
    if (i % static_cast<size_t>(options.shards) != static_cast<size_t>(options.shard)) {
      EmitPosition(manifest, i, real.angles[i], dir, rig.exposures, options.float_frames);
      continue;
    }
    fs::create_directories(partial / dir);
    const Pose& camera_from_luminaire = real.true_camera_from_luminaire[i];
    const RgbImage target = RenderImage(
        target_rays, camera_from_luminaire,
        [&](const Ray& ray, Rng&) {
          const Ray in_board{board_from_luminaire * ray.origin, board_from_luminaire.rotation * ray.direction};
          return BoardRadiance(rig.board, in_board, illuminance, background);
        },
        Seed(rig.seed, kStreamTargetRender, i), options.threads);
    const std::vector<uint16_t> target_px = ExposeFrame(target, false, camera, rig.sensor, rig.exposures.target_s,
                                                        Seed(rig.seed, kStreamTargetNoise, i));
    io::WritePng16(partial / (dir + "/target.png"), target_px.data(), w, h, 1);
    ++summary.frames;

    const auto trace_start = std::chrono::steady_clock::now();
    const RgbImage lamp = RenderImage(
        luminance_rays, camera_from_luminaire,
        [&](const Ray& ray, Rng& rng) {
          TraceStats stats;
          const Eigen::Vector3d l = tracer.Radiance(ray, rng, &stats);
          rays += stats.rays;
          return l;
        },
        Seed(rig.seed, kStreamLuminanceRender, i), options.threads);
    trace_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - trace_start).count();

    EmitPosition(manifest, i, real.angles[i], dir, rig.exposures, options.float_frames);
    for (size_t e = 0; e < rig.exposures.luminance_s.size(); ++e) {
      const double exposure = rig.exposures.luminance_s[e];
      const uint64_t noise_seed = Seed(rig.seed, kStreamLuminanceNoise, i * 64 + e);
      const std::string file = LuminanceFile(dir, e, options.float_frames);
      WriteLuminanceFrame(partial / file, lamp, options, camera, rig.sensor, exposure, noise_seed, defects);
      ++summary.frames;
    }
    if (progress) progress("positions", static_cast<int64_t>(i + 1), static_cast<int64_t>(n_positions));
  }
  manifest << YAML::EndSeq;
  if (photometric) EmitCalibrationFrames(manifest, rig, options, camera, defects, partial, first_shard, &summary.frames);
  manifest << YAML::EndMap;
  summary.positions = static_cast<int>(n_positions);
  WriteFileAtomic(partial / (sharded ? kShardManifestFile : "capture.yaml"), std::string(manifest.c_str()) + "\n");
  if (!first_shard) return Finish(staging, rays, trace_seconds, start, summary);

  // Truth: what a real rig never has.
  CameraPosesRecord record;
  record.true_camera = real.true_camera;
  record.nominal_camera = rig.camera;
  record.angles = real.angles;
  record.true_camera_from_luminaire = real.true_camera_from_luminaire;
  record.nominal_camera_from_luminaire = real.nominal_camera_from_luminaire;
  WriteCameraPosesYaml(partial / "truth" / "camera_poses.yaml", record);
  fs::copy_file(rig_file, partial / "truth" / "rig.yaml");
  fs::copy_file(scene_file, partial / "truth" / "scene.yaml");
  if (options.write_truth_light_field) {
    YAML::Emitter truth_yaml;
    truth_yaml << YAML::BeginMap << YAML::Key << "patches" << YAML::Value << YAML::BeginSeq;
    for (size_t p = 0; p < scene.patches.size(); ++p) {
      TruthOptions truth;
      truth.first_samples = options.truth_first_samples;
      truth.max_samples = options.truth_max_samples;
      truth.target_relative_noise = options.truth_target_noise;
      truth.seed = Seed(rig.seed, kStreamTruth, p);
      truth.threads = options.threads;
      TruthSummary s;
      const TruthField field = TrueLightFieldWithNoise(
          scene, scene.patches[p], options.truth_grid, truth,
          [&](double fraction) {
            if (progress) progress("truth", static_cast<int64_t>(1000 * fraction), 1000);
          },
          &s);
      const std::string& name = scene.patches[p].name;
      io::WriteLightFieldNpy(partial / "truth" / ("lightfield_" + name + ".npy"), field.radiance);
      io::WriteLightFieldNpy(partial / "truth" / ("lightfield_" + name + "_noise_variance.npy"), field.noise_variance);
      truth_yaml << YAML::BeginMap << YAML::Key << "name" << YAML::Value << name << YAML::Key << "grid"
                 << YAML::Value << options.truth_grid.ToString() << YAML::Key << "first_samples" << YAML::Value
                 << truth.first_samples << YAML::Key << "max_samples" << YAML::Value << truth.max_samples
                 << YAML::Key << "target_relative_noise" << YAML::Value << io::Shortest{truth.target_relative_noise}
                 << YAML::Key << "samples" << YAML::Value << s.samples << YAML::Key << "cells_refined"
                 << YAML::Value << s.cells_refined << YAML::Key << "cells_at_max" << YAML::Value << s.cells_at_max
                 << YAML::Key << "seconds" << YAML::Value << io::Shortest{s.seconds} << YAML::Key << "noise_relative_rms"
                 << YAML::Value << io::Shortest{s.noise_relative_rms} << YAML::EndMap;
      summary.truth_noise_relative_rms = std::max(summary.truth_noise_relative_rms, s.noise_relative_rms);
      summary.truth_seconds += s.seconds;
      rays += s.rays;
      trace_seconds += s.seconds;
    }
    truth_yaml << YAML::EndSeq << YAML::EndMap;
    WriteFileAtomic(partial / "truth" / "truth.yaml", std::string(truth_yaml.c_str()) + "\n");
  }

  return Finish(staging, rays, trace_seconds, start, summary);
}

}  // namespace nfp::acquisition

namespace nfp::acquisition {

void MergeCaptureShards(const std::vector<fs::path>& shards, const fs::path& output) {
  if (shards.empty()) throw Error({.file = output.string(), .rule = "no shard directories to merge"});
  if (fs::exists(output) && !(fs::is_directory(output) && fs::is_empty(output))) {
    throw Error({.file = output.string(), .rule = "already exists and is not an empty directory"});
  }
  const std::string manifest = ReadFile(shards[0] / kShardManifestFile, kMaxShardManifestBytes);
  for (size_t k = 1; k < shards.size(); ++k) {
    if (ReadFile(shards[k] / kShardManifestFile, kMaxShardManifestBytes) != manifest) {
      throw Error({.file = (shards[k] / kShardManifestFile).string(),
                   .rule = "differs from " + (shards[0] / kShardManifestFile).string() +
                           ": the shards are not of one simulation"});
    }
  }
  StagingDirectory staging(output, "the capture");
  const fs::path& partial = staging.path();
  for (const fs::path& shard : shards) {
    for (const fs::directory_entry& e : fs::recursive_directory_iterator(shard)) {
      if (!e.is_regular_file()) continue;
      const fs::path relative = fs::relative(e.path(), shard);
      if (relative == kShardManifestFile) continue;
      const fs::path to = partial / relative;
      if (fs::exists(to)) {
        throw Error({.file = e.path().string(), .rule = "is in two shards: the shards overlap (a shard given twice?)"});
      }
      fs::create_directories(to.parent_path());
      fs::copy_file(e.path(), to);
    }
  }
  WriteFileAtomic(partial / "capture.yaml", manifest);
  try {
    ReadCaptureManifest(partial);  // every frame it names is there
  } catch (const Error& e) {
    throw Error({.file = output.string(), .rule = "the " + std::to_string(shards.size()) +
                                                  " shards do not make a whole capture (one missing?): " + e.what()});
  }
  staging.Commit();
}

}  // namespace nfp::acquisition
