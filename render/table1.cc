#include "nfp/render/table1.h"

#include <xxhash.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <sstream>

#include "nfp/codec/slice.h"
#include "nfp/codec/wlf.h"
#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/io/npy.h"

namespace nfp::render {
namespace {

namespace fs = std::filesystem;

constexpr double kBlank = std::numeric_limits<double>::quiet_NaN();
constexpr int64_t kPaperGridSamples = int64_t{32} * 32 * 32 * 32;
// Bump when the way cached fields are made changes (the key covers the inputs).
// v2: Owen-scrambled Sobol sampling, adaptive to a target noise (issue 11).
constexpr const char* kTruthCacheVersion = "nfp-table1-truth-v2";

std::string Format(const char* format, double value) {
  if (std::isnan(value)) return "";
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

std::string Hex64(uint64_t x) {
  char buffer[17];
  std::snprintf(buffer, sizeof buffer, "%016llx", static_cast<unsigned long long>(x));
  return buffer;
}

std::string PatchKey(const Patch& p) {
  std::ostringstream out;
  out.precision(17);
  out << p.name << ' ' << p.origin.transpose() << ' ' << p.tangent.transpose() << ' ' << p.normal.transpose() << ' '
      << p.width_m << ' ' << p.height_m;
  return out.str();
}

}  // namespace

// Lalonde & Fournier, "Interactive Rendering of Wavelet Projected Light
// Fields", Graphics Interface 1999, Table 1 ("% Size" and "% Err." are
// fractions, not percentages; the initial size is 32^4: docs/table1.md).
const std::vector<PaperTable1Scene>& PaperTable1() {
  static const std::vector<PaperTable1Scene> table = {
      {"lamp", kPaperGridSamples, 116.62,
       {{89476, 0.085, 0.0, 0.0, 12.9},
        {26841, 0.025, 17.59, 0.15, 9.8},
        {17894, 0.017, 24.96, 0.21, kBlank},
        {8946, 0.0085, 37.37, 0.32, 3.1}}},
      {"spheres", kPaperGridSamples, 342.57,
       {{488833, 0.47, 0.0, 0.0, kBlank},
        {97764, 0.093, 83.36, 0.24, kBlank},
        {47276, 0.045, 120.87, 0.35, kBlank},
        {4887, 0.0046, 205.42, 0.59, kBlank}}},
      {"room", kPaperGridSamples, 281.34,
       {{541234, 0.51, 0.0, 0.0, 22.0},
        {54122, 0.051, 24.82, 0.09, 9.5},
        {27060, 0.026, 40.06, 0.14, kBlank},
        {5411, 0.0051, 75.54, 0.27, 3.7}}},
  };
  return table;
}

const PaperTable1Scene* FindPaperTable1Scene(const std::string& scene) {
  for (const PaperTable1Scene& s : PaperTable1())
    if (s.scene == scene) return &s;
  return nullptr;
}

std::vector<double> PaperKeepShares(const PaperTable1Scene& scene) {
  std::vector<double> shares;
  for (const PaperTable1Row& row : scene.rows)
    shares.push_back(static_cast<double>(row.kept) / static_cast<double>(scene.rows.front().kept));
  return shares;
}

void Table1Options::Validate() const {
  if (slice_repeats < 1 || slice_repeats > 1000) {
    throw Error({.field = "slice_repeats", .value = std::to_string(slice_repeats), .rule = "must be in [1, 1000]"});
  }
}

Table1Scene ComputeTable1Scene(const std::string& scene, const LightField& field, const Patch& patch,
                               std::span<const double> keep_shares, const Table1Options& options) {
  options.Validate();
  for (double share : keep_shares) {
    if (!(share > 0.0 && share <= 1.0)) {
      throw Error({.field = "keep_shares", .value = std::to_string(share), .rule = "each share must be in (0, 1]"});
    }
  }
  Table1Scene out;
  out.scene = scene;
  out.shape = field.shape();
  out.channels = field.channels();

  codec::EncodeOptions encode;
  encode.colour = options.colour;
  encode.patch = patch;
  encode.budget = codec::Budget::Lossless();
  const codec::CompressedLightField lossless = codec::CompressedLightField::Encode(field, encode);
  out.coefficients = lossless.stats().coefficients;
  out.nonzero = lossless.stats().nonzero_coefficients;
  out.data_rms = lossless.stats().data_rms;

  // Nine directions: the normal and eight at |mu| = 0.5 around it.
  std::vector<std::array<double, 2>> directions = {{0.5, 0.5}};
  for (int k = 0; k < 8; ++k) {
    const double a = k * std::numbers::pi / 4;
    directions.push_back({0.5 + 0.25 * std::cos(a), 0.5 + 0.25 * std::sin(a)});
  }

  for (double share : keep_shares) {
    Table1Row row;
    row.keep_share = share;
    if (share < 1.0) {
      const int64_t keep = std::max<int64_t>(1, std::llround(share * static_cast<double>(out.nonzero)));
      encode.budget = codec::Budget::KeepCount(keep);
    } else {
      encode.budget = codec::Budget::Lossless();
    }
    const codec::CompressedLightField compressed = codec::CompressedLightField::Encode(field, encode);
    const codec::EncodeStats& stats = compressed.stats();
    row.kept = stats.kept_coefficients;
    row.kept_fraction = static_cast<double>(stats.kept_coefficients) / static_cast<double>(stats.coefficients);
    row.rms = RmsDifference(compressed.Decode(), field);
    row.predicted_rms = stats.predicted_rms;
    row.relative_rms = out.data_rms > 0.0 ? row.rms / out.data_rms : 0.0;
    row.wlf_bytes = codec::SerializeWlf(compressed, encode.zstd_level).size();

    volatile float sink = 0.0f;  // keeps the slices from being optimised away
    auto slice_all = [&] {
      float sum = 0.0f;
      for (const auto& d : directions) sum += codec::DirectionalSlice(compressed, d[0], d[1]).data[0];
      sink = sink + sum;
    };
    slice_all();  // warm the caches
    std::vector<double> per_slice_ms;
    for (int r = 0; r < options.slice_repeats; ++r) {
      const auto start = std::chrono::steady_clock::now();
      slice_all();
      const std::chrono::duration<double, std::milli> elapsed = std::chrono::steady_clock::now() - start;
      per_slice_ms.push_back(elapsed.count() / static_cast<double>(directions.size()));
    }
    std::nth_element(per_slice_ms.begin(), per_slice_ms.begin() + per_slice_ms.size() / 2, per_slice_ms.end());
    row.slice_ms = per_slice_ms[per_slice_ms.size() / 2];
    out.rows.push_back(row);
  }
  return out;
}

std::string TruthCacheKey(const std::string& scene_text, const Patch& patch, const GridShape& shape,
                          const acquisition::TruthOptions& options, int tracer_revision) {
  std::ostringstream key;
  key << kTruthCacheVersion << " tracer=" << tracer_revision << '\n'
      << scene_text << '\n'
      << PatchKey(patch) << '\n'
      << shape.ToString() << " first=" << options.first_samples << " max=" << options.max_samples
      << " target=" << Format("%.17g", options.target_relative_noise) << " seed=" << options.seed
      << " bounces=" << options.tracer.max_bounces << " roulette=" << options.tracer.roulette_after
      << " bvh=" << options.tracer.bvh_min_objects << " nee=" << options.tracer.next_event;
  return key.str();
}

LightField CachedTrueLightField(const acquisition::Scene& scene, const std::string& scene_text, const Patch& patch,
                                const GridShape& shape, const acquisition::TruthOptions& options,
                                const fs::path& cache_dir, bool* from_cache, double* seconds,
                                const acquisition::ProgressCallback& progress) {
  options.Validate();
  ValidateGridShape(shape, "grid");
  const std::string k = TruthCacheKey(scene_text, patch, shape, options);
  const fs::path path = cache_dir / (scene.name + "_" + patch.name + "_" + shape.ToString() + "_" +
                                     Hex64(XXH64(k.data(), k.size(), 0)) + ".npy");
  if (from_cache) *from_cache = false;
  if (seconds) *seconds = 0.0;
  // Beside each entry, the time its tracing took (for the table's notes).
  const fs::path seconds_path = fs::path(path.string() + ".seconds");
  if (fs::exists(path)) {
    try {
      LightField cached = io::ReadLightFieldNpy(path);
      if (cached.shape() == shape && cached.channels() == 3) {
        cached.CheckFinite(path.string());
        if (from_cache) *from_cache = true;
        if (seconds && fs::exists(seconds_path)) {
          const double traced = std::strtod(ReadFile(seconds_path, 64).c_str(), nullptr);
          *seconds = std::isfinite(traced) && traced > 0 ? traced : 0.0;
        }
        return cached;
      }
    } catch (const Error&) {
      // An unreadable or foreign entry is rebuilt below and overwritten.
    }
  }
  acquisition::TruthSummary summary;
  LightField field = acquisition::TrueLightField(scene, patch, shape, options, progress, &summary);
  if (seconds) *seconds = summary.seconds;
  std::error_code ec;
  fs::create_directories(cache_dir, ec);
  if (ec) throw Error({.file = cache_dir.string(), .rule = "cannot create the cache directory: " + ec.message()});
  io::WriteLightFieldNpy(path, field);
  WriteFileAtomic(seconds_path, Format("%.3f\n", summary.seconds));
  return field;
}

namespace {

// Written by hand: what differs between the paper's experiment and ours. It
// must not depend on the numbers, which are regenerated.
constexpr const char* kNotes = R"(## How to read this table (written by hand; independent of the numbers)

- **Thresholds.** The paper's rows keep fixed shares of the lossless
  (non-zero) coefficient count: 0.3, 0.2, 0.1 (lamp), 0.2, 0.0967, 0.01
  (spheres), 0.1, 0.05, 0.01 (room), to within a coefficient. We keep the
  same shares of our own non-zero count, the largest magnitudes first.
- **Scenes.** Ours are reconstructions of the paper's from its one-line
  descriptions (`configs/scenes/*.yaml`, `docs/scenes.md`): the same kind of
  object, not its geometry, luminances or units. Absolute RMS values do not
  compare; the relative error at a given share is the comparison that means
  something, and even it depends on how much sharp detail each version has.
- **Counting.** Our fields are RGB coded as three trees, as the paper stores
  "red, green, and blue channels separately"; coefficients are counted over
  samples x channels (3 x 32^4), and the kept fraction divides by that. The
  paper divides by 32^4 (its "1048756" is a typo for 1048576) and does not
  say how it counts channels.
- **Non-zero coefficients.** A coefficient is zero only where its whole
  support is dark. Our lamp's diffuse housing and our room's lit walls send
  light through every part of the patch in every direction inside the
  direction disk, and Monte Carlo noise (below) reaches every cell that sees
  anything, so nearly every coefficient inside the disk is non-zero; only the
  spheres, on a black background, leave most of the field dark. The paper's
  lamp (0.085 non-zero) must have been dark almost everywhere, or counted
  tiny values as zero; it does not say.
- **Truth.** Each cell is a Monte Carlo average (stratified sub-samples per
  cell and axis, listed per scene), so it carries some noise, which no
  wavelet compresses; the paper's ray tracer sampled in its own way.
- **Error.** "RMS" is measured by decoding and comparing with the encoded
  field; "eq. 5" is the error predicted from the dropped coefficients
  (Parseval; they agree to float rounding). "rel." is RMS over the data RMS,
  the paper's "% Err." as a fraction.
- **Time.** Our breadth-first directional slice (`codec/slice.h`, the paper's
  section 3.7), full resolution, one thread, median of repeats, on the machine
  named above; the paper's are for an SGI R10000 (a PC ran about 5x faster,
  it says). Only the trend with the kept share compares. Blank cells are
  blank in the paper.
)";

}  // namespace

std::string FormatTable1Markdown(std::span<const Table1Scene> scenes, const std::string& command,
                                 const std::string& generated_utc, const std::string& machine) {
  std::ostringstream out;
  out << "# Table 1 of Lalonde & Fournier (1999), reproduced\n\n";
  out << "<!-- Generated file: do not edit. Regenerate with the command below. -->\n";
  out << "Generated by `" << command << "` on " << generated_utc << ". Slices timed on " << machine << ".\n\n";
  out << kNotes << "\n";
  for (const Table1Scene& s : scenes) {
    const PaperTable1Scene* paper = FindPaperTable1Scene(s.scene);
    out << "## " << s.scene << "\n\n";
    out << "Ours: grid " << s.shape.ToString() << ", " << s.channels << " channels, " << s.coefficients
        << " coefficients, " << s.nonzero << " non-zero after the transform (" << Format("%.3g", double(s.nonzero) / double(s.coefficients))
        << "), data RMS " << Format("%.2f", s.data_rms) << "; true light field sampled to " << Format("%.3g", 100 * s.truth_target_noise)
        << " % relative RMS noise (target)";
    if (s.truth_seconds > 0) out << " (traced in " << Format("%.1f", s.truth_seconds) << " s)";
    if (s.truth_from_cache) out << " (read from the cache)";
    out << ".";
    if (paper) {
      out << " Paper: " << paper->initial_size << " coefficients, " << paper->rows.front().kept
          << " non-zero, data RMS " << Format("%.2f", paper->data_rms) << ".";
    }
    out << "\n\n";
    out << "| share kept | # coef. | kept fraction | RMS | eq. 5 | rel. | slice ms | wlf bytes |"
           " paper # coef. | paper % size | paper RMS | paper % err. | paper ms (R10000) |\n";
    out << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (size_t i = 0; i < s.rows.size(); ++i) {
      const Table1Row& r = s.rows[i];
      out << "| " << (r.keep_share >= 1.0 ? std::string("lossless") : Format("%.3g", r.keep_share)) << " | " << r.kept
          << " | " << Format("%.3g", r.kept_fraction) << " | " << Format("%.2f", r.rms) << " | "
          << Format("%.2f", r.predicted_rms) << " | " << Format("%.3f", r.relative_rms) << " | "
          << Format("%.3f", r.slice_ms) << " | " << r.wlf_bytes << " |";
      if (paper && i < paper->rows.size()) {
        const PaperTable1Row& p = paper->rows[i];
        out << ' ' << p.kept << " | " << Format("%g", p.size_fraction) << " | " << Format("%.2f", p.rms) << " | "
            << Format("%g", p.relative_rms) << " | " << Format("%g", p.time_ms) << " |";
      } else {
        out << " | | | | |";
      }
      out << "\n";
    }
    out << "\n";
  }
  return out.str();
}

std::string FormatTable1Text(std::span<const Table1Scene> scenes) {
  std::ostringstream out;
  char line[256];
  for (const Table1Scene& s : scenes) {
    const PaperTable1Scene* paper = FindPaperTable1Scene(s.scene);
    std::snprintf(line, sizeof line, "%s  %s x %d  non-zero %lld of %lld  data RMS %.2f%s\n", s.scene.c_str(),
                  s.shape.ToString().c_str(), s.channels, static_cast<long long>(s.nonzero),
                  static_cast<long long>(s.coefficients), s.data_rms,
                  paper ? (" (paper " + Format("%.2f", paper->data_rms) + ")").c_str() : "");
    out << line;
    std::snprintf(line, sizeof line, "  %-9s %9s %9s %9s %7s %9s | %8s %7s %8s %6s %6s\n", "share", "# coef", "kept",
                  "RMS", "rel", "slice ms", "paper #", "% size", "RMS", "% err", "ms");
    out << line;
    for (size_t i = 0; i < s.rows.size(); ++i) {
      const Table1Row& r = s.rows[i];
      const std::string share = r.keep_share >= 1.0 ? "lossless" : Format("%.3g", r.keep_share);
      std::snprintf(line, sizeof line, "  %-9s %9lld %9.3g %9.2f %7.3f %9.3f |", share.c_str(),
                    static_cast<long long>(r.kept), r.kept_fraction, r.rms, r.relative_rms, r.slice_ms);
      out << line;
      if (paper && i < paper->rows.size()) {
        const PaperTable1Row& p = paper->rows[i];
        std::snprintf(line, sizeof line, " %8lld %7g %8.2f %6g %6s", static_cast<long long>(p.kept), p.size_fraction,
                      p.rms, p.relative_rms, Format("%g", p.time_ms).c_str());
        out << line;
      }
      out << "\n";
    }
  }
  return out.str();
}

}  // namespace nfp::render
