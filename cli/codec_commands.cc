// encode, decode, info, eval, slice: thin wrappers over nfp::codec and nfp::io.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/commands.h"
#include "cli/report.h"
#include "nfp/codec/codec.h"
#include "nfp/codec/photometry.h"
#include "nfp/codec/slice.h"
#include "nfp/codec/wlf.h"
#include "nfp/core/error.h"
#include "nfp/io/exr_atlas.h"
#include "nfp/io/image.h"
#include "nfp/io/npy.h"

namespace nfp::cli {
namespace {

namespace fs = std::filesystem;

std::string Extension(const fs::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

LightField ReadDense(const fs::path& path) {
  const std::string ext = Extension(path);
  if (ext == ".npy") return io::ReadLightFieldNpy(path);
  if (ext == ".exr") return io::ReadLightFieldExr(path);
  throw Error({.file = path.string(), .rule = "unknown light-field format: use .npy or .exr"});
}

void WriteDense(const fs::path& path, const LightField& field) {
  const std::string ext = Extension(path);
  if (ext == ".npy") return io::WriteLightFieldNpy(path, field);
  if (ext == ".exr") return io::WriteLightFieldExr(path, field);
  throw Error({.file = path.string(), .rule = "unknown light-field format: use .npy or .exr"});
}

// ---------------------------------------------------------------- encode
struct EncodeArgs {
  std::string input, output;
  int64_t keep = 0, bytes = 0;
  double rms = -1, rel_rms = -1;
  bool lossless = false;
  int quant_bits = 0;
  double quant_step = 0;
  bool quant_auto = false;
  double quant_share = 0.25;
  std::string colour = "joint";
  double chroma_weight = 1.0;
  std::vector<double> patch_size = {1.0, 1.0};
  std::string units = "cd/m^2";
  int zstd_level = 19;
};

int RunEncode(const EncodeArgs& a) {
  EncodeOptions options;
  if (a.keep > 0) options.budget = Budget::KeepCount(a.keep);
  else if (a.rms >= 0) options.budget = Budget::Rms(a.rms);
  else if (a.rel_rms >= 0) options.budget = Budget::RelativeRms(a.rel_rms);
  else if (a.bytes > 0) options.budget = Budget::Bytes(a.bytes);
  else options.budget = Budget::Lossless();
  if (a.quant_bits > 0) options.quantization = {Quantization::Kind::kBitsPerLevel, a.quant_bits};
  else if (a.quant_step > 0) options.quantization = {Quantization::Kind::kStep, 12, a.quant_step};
  else if (a.quant_auto) options.quantization = {Quantization::Kind::kAutoStep, 12, 0.0, a.quant_share};
  options.colour = codec::ParseColourMode(a.colour);
  options.channel_weights = {1.0, a.chroma_weight, a.chroma_weight, 1.0};
  options.patch.width_m = a.patch_size[0];
  options.patch.height_m = a.patch_size[1];
  options.units = a.units;
  options.zstd_level = a.zstd_level;
  const LightField field = ReadDense(a.input);
  CompressedLightField compressed = CompressedLightField::Encode(field, options);
  const uint64_t file_bytes = codec::WriteWlf(a.output, compressed, options.zstd_level);
  std::printf("encoded %s -> %s\n", a.input.c_str(), a.output.c_str());
  PrintSummary(compressed, file_bytes, stdout);
  return 0;
}

// ---------------------------------------------------------------- decode, info
int RunDecode(const std::string& input, const std::string& output) {
  const CompressedLightField compressed = codec::ReadWlf(input);
  WriteDense(output, compressed.Decode());
  std::printf("decoded %s (%s x %d channels) -> %s\n", input.c_str(), compressed.shape().ToString().c_str(),
              compressed.channels(), output.c_str());
  return 0;
}

int RunInfo(const std::string& input, bool json) {
  CompressedLightField compressed = codec::ReadWlf(input);
  if (json) {
    std::printf("%s\n", SummaryJson(compressed, compressed.stats().file_bytes).dump(2).c_str());
  } else {
    std::printf("%s\n", input.c_str());
    PrintSummary(compressed, compressed.stats().file_bytes, stdout);
  }
  return 0;
}

// ---------------------------------------------------------------- eval
int RunEval(const std::string& input, const std::string& points_path, const std::string& output,
            const std::string& interp) {
  const CompressedLightField compressed = codec::ReadWlf(input);
  const io::NpyArray points = io::ReadNpy(points_path);
  if (points.shape.size() != 2 || points.shape[1] != 4) {
    throw Error({.file = points_path, .field = "shape",
                 .rule = "points must be an N x 4 array of (u, v, kappa, lambda)"});
  }
  const int64_t n = points.shape[0];
  for (int64_t i = 0; i < n; ++i)
    for (int a = 0; a < 4; ++a) {
      const float x = points.data[4 * i + a];
      if (!(x >= 0.0f && x <= 1.0f)) {
        throw Error({.file = points_path, .field = "row " + std::to_string(i) + ", column " + std::to_string(a),
                     .value = std::to_string(x), .rule = "coordinates must be in [0, 1]"});
      }
    }
  codec::Interpolation mode;
  if (interp == "nearest") mode = codec::Interpolation::kNearest;
  else if (interp == "quadrilinear") mode = codec::Interpolation::kQuadrilinear;
  else throw Error({.field = "--interp", .value = interp, .rule = "must be nearest or quadrilinear"});
  std::vector<float> values(static_cast<size_t>(n) * compressed.channels());
  compressed.EvalBatch(points.data, mode, values);
  std::vector<int64_t> shape = {n};
  if (compressed.channels() > 1) shape.push_back(compressed.channels());
  io::WriteNpy(output, shape, values);
  std::printf("evaluated %lld points (%s) -> %s\n", static_cast<long long>(n), interp.c_str(), output.c_str());
  return 0;
}

// ---------------------------------------------------------------- slice
struct SliceArgs {
  std::string input, output;
  double kappa = -1, lambda = -1, u = -1, v = -1;
  int level = -1;
  std::string filter = "mipmap";
};

int RunSlice(const SliceArgs& a) {
  const CompressedLightField compressed = codec::ReadWlf(a.input);
  codec::SliceOptions options;
  options.level = a.level;
  if (a.filter == "mipmap") options.filter = codec::SliceFilter::kMipmap;
  else if (a.filter == "truncate") options.filter = codec::SliceFilter::kTruncate;
  else throw Error({.field = "--filter", .value = a.filter, .rule = "must be mipmap or truncate"});
  const bool directional = a.kappa >= 0 || a.lambda >= 0;
  const bool positional = a.u >= 0 || a.v >= 0;
  if (directional == positional) {
    throw Error({.field = "slice", .rule = "give either --kappa and --lambda, or --u and --v"});
  }
  const codec::Image image = directional ? codec::DirectionalSlice(compressed, a.kappa, a.lambda, options)
                                         : codec::PositionalSlice(compressed, a.u, a.v, options);
  io::WriteImage(a.output, image.data.data(), image.width, image.height, image.channels, true);
  std::printf("slice %dx%d -> %s\n", image.width, image.height, a.output.c_str());
  return 0;
}

}  // namespace

void SetupEncode(CLI::App& app, Run& run) {
  auto a = std::make_shared<EncodeArgs>();
  app.add_option("input", a->input, "dense light field, .npy (Nl, Nk, Nv, Nu[, C]) or .exr atlas")->required();
  app.add_option("-o,--output", a->output, "output .wlf file")->required();
  auto* budget = app.add_option_group("budget", "what to keep (default: lossless)");
  budget->add_option("--keep", a->keep, "keep this many coefficients")->check(CLI::PositiveNumber);
  budget->add_option("--rms", a->rms, "largest RMS error, units of L")->check(CLI::NonNegativeNumber);
  budget->add_option("--rel-rms", a->rel_rms, "largest RMS error over the data's RMS")->check(CLI::NonNegativeNumber);
  budget->add_option("--bytes", a->bytes, "largest file size in bytes")->check(CLI::PositiveNumber);
  budget->add_flag("--lossless", a->lossless, "keep every non-zero coefficient");
  budget->require_option(0, 1);
  auto* quant = app.add_option_group("quantization", "how kept values are stored (default: float32)");
  quant->add_option("--quant-bits", a->quant_bits, "bits per level, 8 to 16")->check(CLI::Range(8, 16));
  quant->add_option("--quant-step", a->quant_step, "one uniform step, units of L")->check(CLI::PositiveNumber);
  quant->add_flag("--quant-auto", a->quant_auto, "a step chosen from the error budget");
  quant->require_option(0, 1);
  app.add_option("--quant-share", a->quant_share, "share of the squared-error budget given to rounding (--quant-auto)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--colour", a->colour, "separate, joint, opponent or joint-opponent (the last two RGB only)")
      ->check(CLI::IsMember({"separate", "joint", "opponent", "joint-opponent"}));
  app.add_option("--chroma-weight", a->chroma_weight, "ranking weight of channels 1 and 2 (opponent chroma)")
      ->check(CLI::PositiveNumber);
  app.add_option("--patch-size", a->patch_size, "patch width and height in metres")->expected(2);
  app.add_option("--units", a->units, "units of L");
  app.add_option("--zstd-level", a->zstd_level, "entropy coder effort, 1 to 22")->check(CLI::Range(1, 22));
  app.callback([&run, a] { run = [a] { return RunEncode(*a); }; });
}

void SetupDecode(CLI::App& app, Run& run) {
  auto a = std::make_shared<std::pair<std::string, std::string>>();
  app.add_option("input", a->first, ".wlf file")->required();
  app.add_option("-o,--output", a->second, "output .npy or .exr")->required();
  app.callback([&run, a] { run = [a] { return RunDecode(a->first, a->second); }; });
}

void SetupInfo(CLI::App& app, Run& run) {
  auto input = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  app.add_option("input", *input, ".wlf file")->required();
  app.add_flag("--json", *json, "print JSON");
  app.callback([&run, input, json] { run = [input, json] { return RunInfo(*input, *json); }; });
}

void SetupEval(CLI::App& app, Run& run) {
  struct Args {
    std::string input, points, output, interp = "nearest";
  };
  auto a = std::make_shared<Args>();
  app.add_option("input", a->input, ".wlf file")->required();
  app.add_option("--points", a->points, "N x 4 .npy of (u, v, kappa, lambda) in [0, 1]")->required();
  app.add_option("-o,--output", a->output, "output .npy: (N,) or (N, C)")->required();
  app.add_option("--interp", a->interp, "nearest (cell value) or quadrilinear");
  app.callback([&run, a] { run = [a] { return RunEval(a->input, a->points, a->output, a->interp); }; });
}

void SetupSlice(CLI::App& app, Run& run) {
  auto a = std::make_shared<SliceArgs>();
  app.add_option("input", a->input, ".wlf file")->required();
  app.add_option("--kappa", a->kappa, "fixed direction, Nusselt kappa in [0, 1]");
  app.add_option("--lambda", a->lambda, "fixed direction, Nusselt lambda in [0, 1]");
  app.add_option("--u", a->u, "fixed point on the patch, u in [0, 1]");
  app.add_option("--v", a->v, "fixed point on the patch, v in [0, 1]");
  app.add_option("--level", a->level, "levels of detail to keep (default: all)");
  app.add_option("--filter", a->filter, "mipmap (exact box filter) or truncate (drop finer levels)");
  app.add_option("-o,--output", a->output, "output .png (16-bit, normalised) or .exr (float)")->required();
  app.callback([&run, a] { run = [a] { return RunSlice(*a); }; });
}

}  // namespace nfp::cli
