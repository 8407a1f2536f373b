// The blockwise encode (codec/blockwise.h) against the whole-grid encode of
// the same light field, in one run (scripts/scaling.py, section "blocks").
//
//   blockwise_encode FIELD.npy SIDE_LOG2 BUDGET
//       BUDGET: lossless, or rel_rms:F (a relative RMS with the automatic
//       quantization step, as the presets encode)
//
// Encodes FIELD whole, then block by block with blocks of 2^SIDE_LOG2 x
// 2^SIDE_LOG2 spatial cells and assembles them; checks that the two .wlf
// serializations are the same bytes (exit status 1 if not). Memory is the
// growth of the resident set over what the process held before each phase
// (the light field and the blocks done so far), read from /proc/self/status
// VmHWM after resetting it through /proc/self/clear_refs (Linux 4.0 and
// later); malloc_trim hands freed memory back first so that each phase
// starts from what it is given. Output is one line of key=value pairs.
#include <malloc.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "nfp/codec/blockwise.h"
#include "nfp/codec/wlf.h"
#include "nfp/core/error.h"
#include "nfp/io/npy.h"

namespace nfp {
namespace {

int64_t StatusKiB(const std::string& key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(key + ":", 0) == 0) return std::atoll(line.c_str() + key.size() + 1);
  throw Error({.file = "/proc/self/status", .field = key, .rule = "missing"});
}

// Starts a phase: returns the resident set the phase starts from, in KiB.
int64_t StartPhase() {
  malloc_trim(0);
  std::ofstream("/proc/self/clear_refs") << "5";
  return StatusKiB("VmRSS");
}

double PeakMiB(int64_t start_kib) { return static_cast<double>(StatusKiB("VmHWM") - start_kib) / 1024.0; }

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

int Run(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: blockwise_encode FIELD.npy SIDE_LOG2 lossless|rel_rms:F\n");
    return 2;
  }
  const LightField field = io::ReadLightFieldNpy(argv[1]);
  const int side_log2 = std::atoi(argv[2]);
  const std::string budget = argv[3];
  codec::EncodeOptions options;
  if (budget.rfind("rel_rms:", 0) == 0) {
    options.budget = codec::Budget::RelativeRms(std::atof(budget.c_str() + 8));
    options.quantization.kind = codec::Quantization::Kind::kAutoStep;
  } else if (budget != "lossless") {
    throw Error({.field = "BUDGET", .value = budget, .rule = "must be lossless or rel_rms:F"});
  }
  std::printf("grid=%s channels=%d field_mib=%.1f", field.shape().ToString().c_str(), field.channels(),
              static_cast<double>(field.data().size()) * 4 / 1048576.0);
  // Encode sums the data energy along the spatial tree (encode_internal.h);
  // before the blockwise encode it summed the samples in memory order. How
  // far apart the two RMS are:
  double sequential = 0.0;
  for (float x : field.data()) sequential += double{x} * x;

  std::string whole_bytes;
  {
    const int64_t start = StartPhase();
    const auto t0 = std::chrono::steady_clock::now();
    const codec::CompressedLightField whole = codec::CompressedLightField::Encode(field, options);
    const double seconds = Seconds(t0);
    const double peak = PeakMiB(start);
    whole_bytes = codec::SerializeWlf(whole, options.zstd_level);
    const double n = static_cast<double>(field.data().size());
    const double sequential_rms = std::sqrt(sequential / n);
    std::printf(" whole_s=%.3f whole_peak_mib=%.1f kept=%lld nonzero=%lld wlf_bytes=%zu data_rms_rel_diff=%.3g", seconds, peak,
                static_cast<long long>(whole.stats().kept_coefficients),
                static_cast<long long>(whole.stats().nonzero_coefficients), whole_bytes.size(),
                sequential_rms > 0 ? whole.stats().data_rms / sequential_rms - 1.0 : 0.0);
  }

  const codec::SpatialBlocks blocks(field.shape(), side_log2);
  std::vector<codec::BlockCoefficients> parts;
  double block_s_max = 0.0, block_s_sum = 0.0, block_peak_max = 0.0, parts_mib = 0.0;
  for (int64_t b = 0; b < blocks.count(); ++b) {
    const int64_t start = StartPhase();
    const auto t0 = std::chrono::steady_clock::now();
    parts.push_back(codec::TransformBlock(blocks, b, codec::ExtractBlock(field, blocks, b), options));
    const double seconds = Seconds(t0);
    block_peak_max = std::max(block_peak_max, PeakMiB(start));
    block_s_max = std::max(block_s_max, seconds);
    block_s_sum += seconds;
    parts_mib += static_cast<double>(parts.back().bytes()) / 1048576.0;
  }
  const int64_t start = StartPhase();
  const auto t0 = std::chrono::steady_clock::now();
  const codec::CompressedLightField assembled = codec::AssembleBlocks(blocks, std::move(parts), options);
  const double assemble_s = Seconds(t0);
  const double assemble_peak = PeakMiB(start);
  const bool identical = codec::SerializeWlf(assembled, options.zstd_level) == whole_bytes;
  std::printf(" side_log2=%d blocks=%lld block_cells=%lld block_s_max=%.3f block_s_sum=%.3f block_peak_mib_max=%.1f"
              " parts_mib=%.1f assemble_s=%.3f assemble_peak_mib=%.1f identical=%d\n",
              side_log2, static_cast<long long>(blocks.count()),
              static_cast<long long>(blocks.block_shape().samples()), block_s_max, block_s_sum, block_peak_max,
              parts_mib, assemble_s, assemble_peak, identical ? 1 : 0);
  return identical ? 0 : 1;
}

}  // namespace
}  // namespace nfp

int main(int argc, char** argv) {
  try {
    return nfp::Run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "blockwise_encode: %s\n", e.what());
    return 2;
  }
}
