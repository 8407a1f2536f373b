// The paper's Table 1, reproduced on our scenes.
//
// Lalonde & Fournier (GI 1999, section 4, Table 1) sample three light fields
// (lamp, spheres, room) at 32^4, encode each losslessly and at three
// thresholds, and list kept coefficients, "% Size" (the kept fraction of the
// 32^4 coefficients), RMS error, "% Err." (RMS error over the data RMS, a
// fraction) and the breadth-first slice time (section 3.7, milliseconds on an
// SGI R10000). Its thresholds keep a fixed share of the lossless (non-zero)
// coefficients: kept / lossless is 0.3, 0.2, 0.1 for the lamp, 0.2, 0.0967,
// 0.01 for the spheres and 0.1, 0.05, 0.01 for the room, to within a
// coefficient. We keep the same shares of our own non-zero coefficients.
//
// The paper's figures are typed here once as data (PaperTable1); everything
// else is computed: ComputeTable1Scene encodes a field at those shares and
// measures the error by a real decode, and FormatTable1Markdown writes the
// side-by-side table.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "nfp/acquisition/light_field.h"
#include "nfp/acquisition/scene.h"
#include "nfp/acquisition/tracer.h"
#include "nfp/codec/codec.h"
#include "nfp/core/grid.h"
#include "nfp/core/patch.h"

namespace nfp::render {

// One row of the paper's Table 1, as printed (blank cells are NaN).
struct PaperTable1Row {
  int64_t kept = 0;          // "# Coef."
  double size_fraction = 0;  // "% Size" (a fraction of 32^4)
  double rms = 0;            // "RMS Err."
  double relative_rms = 0;   // "% Err." (a fraction)
  double time_ms = 0;        // "Time" (ms, SGI R10000); NaN where blank
};
struct PaperTable1Scene {
  std::string scene;           // "lamp", "spheres", "room"
  int64_t initial_size = 0;    // 32^4 (the paper prints 1048756, a typo)
  double data_rms = 0;         // "Dataset RMS"
  std::vector<PaperTable1Row> rows;  // lossless first
};
// Lalonde & Fournier 1999, Table 1, in the paper's order (lamp, spheres, room).
const std::vector<PaperTable1Scene>& PaperTable1();
// The paper's entry for `scene`, or nullptr.
const PaperTable1Scene* FindPaperTable1Scene(const std::string& scene);
// Per row, kept / kept of the lossless row (1 for the lossless row itself).
std::vector<double> PaperKeepShares(const PaperTable1Scene& scene);

struct Table1Options {
  // The paper stores R, G and B separately (section 5), so one tree per channel.
  codec::ColourMode colour = codec::ColourMode::kSeparate;
  int slice_repeats = 15;  // timed repeats; the median is reported, in [1, 1000]
  // Throws nfp::Error naming the field out of range.
  void Validate() const;
};

// One threshold of one scene.
struct Table1Row {
  double keep_share = 1.0;        // of the lossless (non-zero) coefficients; 1: lossless
  int64_t kept = 0;               // kept coefficients (EncodeStats::kept_coefficients)
  double kept_fraction = 0;       // kept / coefficients (samples x channels)
  double rms = 0;                 // measured: RMS of Decode() - field over samples x channels
  double predicted_rms = 0;       // equation 5 (EncodeStats::predicted_rms)
  double relative_rms = 0;        // rms / data RMS
  double slice_ms = 0;            // median over repeats of one full-resolution directional slice
  uint64_t wlf_bytes = 0;         // size of the .wlf serialization
};
struct Table1Scene {
  std::string scene;
  GridShape shape;
  int channels = 0;
  int64_t coefficients = 0;       // samples x channels
  int64_t nonzero = 0;            // what lossless keeps
  double data_rms = 0;
  std::vector<Table1Row> rows;
  // How the field was made (for the table's notes; filled by the caller).
  double truth_target_noise = 0;  // TruthOptions::target_relative_noise
  double truth_seconds = 0;       // tracing time (when the cache entry was made, if cached); 0 if unknown
  bool truth_from_cache = false;
};

// Encodes `field` losslessly and at each share in `keep_shares` (in (0, 1];
// 1 is lossless, others keep round(share * non-zero) coefficients, the
// largest), decodes each to measure its RMS error, and times directional
// slices (the median over options.slice_repeats of the mean over a fixed set
// of nine directions). Throws nfp::Error for an invalid share or options.
Table1Scene ComputeTable1Scene(const std::string& scene, const LightField& field, const Patch& patch,
                               std::span<const double> keep_shares, const Table1Options& options = {});

// The text CachedTrueLightField hashes to name a cache entry: the cache
// format's version, `tracer_revision` (acquisition::kTracerRevision: a tracer
// whose output changed must not reuse old entries), the scene file's text, the
// patch, the grid and the truth options.
std::string TruthCacheKey(const std::string& scene_text, const Patch& patch, const GridShape& shape,
                          const acquisition::TruthOptions& options,
                          int tracer_revision = acquisition::kTracerRevision);

// The true light field of `scene` over `patch` (acquisition::TrueLightField),
// read from `cache_dir` when an entry with the same key exists (TruthCacheKey
// with this build's tracer revision, hashed with XXH64),
// else computed and stored there (.npy, atomically). A cache entry that cannot
// be read or does not match is recomputed. `from_cache` and `seconds` (the
// tracing time, now or when the entry was made; 0 if unknown) are filled
// when given.
LightField CachedTrueLightField(const acquisition::Scene& scene, const std::string& scene_text,
                                const Patch& patch, const GridShape& shape,
                                const acquisition::TruthOptions& options,
                                const std::filesystem::path& cache_dir, bool* from_cache = nullptr,
                                double* seconds = nullptr,
                                const acquisition::ProgressCallback& progress = {});

// The markdown of docs/table1.md: a generated-file header naming `command`
// and `generated_utc`, the hand-written notes, then per scene our rows beside
// the paper's. `machine` describes where the slices were timed.
std::string FormatTable1Markdown(std::span<const Table1Scene> scenes, const std::string& command,
                                 const std::string& generated_utc, const std::string& machine);

// The same numbers as a plain-text table for the terminal.
std::string FormatTable1Text(std::span<const Table1Scene> scenes);

}  // namespace nfp::render
