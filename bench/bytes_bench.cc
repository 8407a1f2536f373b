// File size at equal measured RMS: .wlf against zfp fixed accuracy, and the
// colour modes against each other. Sizes are deterministic, so each
// case is measured once per process and repetitions report the same
// counters; the time column of these benchmarks means nothing.
//
// The .wlf error is measured on the parsed file's decode, not predicted.
#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <tuple>

#include "bench_fields.h"
#include "nfp/codec/wlf.h"

namespace nfp::bench {
namespace {

// Relative RMS targets, in thousandths (benchmark arguments are integers):
// near-lossless, the speed benchmarks' setting, and a coarse preview.
constexpr int kPermilleFine = 10, kPermilleMid = 50, kPermilleCoarse = 150;

struct WlfMeasure {
  uint64_t bytes = 0;
  double rms = 0.0;
  LightField decoded;
};

WlfMeasure EncodeAndMeasure(const LightField& field, double relative_rms,
                            codec::Quantization::Kind quantization, codec::ColourMode colour) {
  codec::EncodeOptions options;
  options.budget = codec::Budget::RelativeRms(relative_rms);
  options.quantization.kind = quantization;
  options.colour = colour;
  const std::string bytes = codec::SerializeWlf(codec::CompressedLightField::Encode(field, options));
  WlfMeasure m;
  m.bytes = bytes.size();
  m.decoded = codec::ParseWlf(bytes, "bench").Decode();
  m.rms = RmsDifference(m.decoded, field);
  return m;
}

struct BytesCase {
  WlfMeasure wlf, wlf_float;
  ZfpMatch zfp, zfp_for_float;
  double data_rms = 0.0;
};

const BytesCase& GetBytesCase(int n, int permille, int channels) {
  static std::map<std::tuple<int, int, int>, BytesCase> cache;
  const auto key = std::make_tuple(n, permille, channels);
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  const LightField& field = LampField(n, channels);
  const double r = permille / 1000.0;
  BytesCase c;
  c.data_rms = field.Rms();
  // The codec's default colour mode: what a user gets.
  const codec::ColourMode colour = codec::EncodeOptions{}.colour;
  c.wlf = EncodeAndMeasure(field, r, codec::Quantization::Kind::kAutoStep, colour);
  c.wlf_float = EncodeAndMeasure(field, r, codec::Quantization::Kind::kNone, colour);
  c.wlf.decoded = {};
  c.wlf_float.decoded = {};
  c.zfp = ZfpForRms(field, c.wlf.rms);
  c.zfp_for_float = ZfpForRms(field, c.wlf_float.rms);
  return cache.emplace(key, std::move(c)).first->second;
}

// Args: n, relative RMS in thousandths, channels.
void BM_Bytes_WlfVsZfp(benchmark::State& state) {
  const BytesCase& c = GetBytesCase(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)),
                                    static_cast<int>(state.range(2)));
  for (auto _ : state) benchmark::DoNotOptimize(&c);
  state.counters["wlf_bytes"] = double(c.wlf.bytes);
  state.counters["wlf_rms"] = c.wlf.rms;
  state.counters["zfp_bytes"] = double(c.zfp.bytes);
  state.counters["zfp_rms"] = c.zfp.rms;
  state.counters["zfp_tolerance"] = c.zfp.tolerance;
  state.counters["zfp_bytes_above"] = double(c.zfp.bytes_above);
  state.counters["zfp_rms_above"] = c.zfp.rms_above;
  state.counters["ratio"] = double(c.wlf.bytes) / double(c.zfp.bytes);
  state.counters["wlf_float_bytes"] = double(c.wlf_float.bytes);
  state.counters["wlf_float_rms"] = c.wlf_float.rms;
  state.counters["zfp_bytes_at_float_rms"] = double(c.zfp_for_float.bytes);
  state.counters["ratio_float"] = double(c.wlf_float.bytes) / double(c.zfp_for_float.bytes);
  state.counters["data_rms"] = c.data_rms;
}

double LuminanceRms(const LightField& a, const LightField& b) {
  double e = 0.0;
  const int64_t n = a.samples();
  for (int64_t i = 0; i < n; ++i) {
    double ya = 0.0, yb = 0.0;
    for (int c = 0; c < 3; ++c) {
      ya += kLuminanceWeights[c] * a.channel(c)[i];
      yb += kLuminanceWeights[c] * b.channel(c)[i];
    }
    e += (ya - yb) * (ya - yb);
  }
  return std::sqrt(e / double(n));
}

double LuminanceOfRms(const LightField& f) {
  double y2 = 0.0;
  for (int64_t i = 0; i < f.samples(); ++i) {
    double y = 0.0;
    for (int c = 0; c < 3; ++c) y += kLuminanceWeights[c] * f.channel(c)[i];
    y2 += y * y;
  }
  return std::sqrt(y2 / double(f.samples()));
}

// Args: n, relative RMS in thousandths, colour mode. RGB lamp, auto step.
void BM_Colour(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const double r = static_cast<double>(state.range(1)) / 1000.0;
  const auto mode = static_cast<codec::ColourMode>(state.range(2));
  static std::map<std::tuple<int, int, int>, std::array<double, 6>> cache;
  const auto key = std::make_tuple(n, int(state.range(1)), int(state.range(2)));
  if (!cache.count(key)) {
    const LightField& field = LampField(n, 3);
    const WlfMeasure m = EncodeAndMeasure(field, r, codec::Quantization::Kind::kAutoStep, mode);
    const double y_rms = LuminanceOfRms(field);
    const double luma_rms = LuminanceRms(m.decoded, field);
    cache[key] = {double(m.bytes), m.rms, m.rms / field.Rms(), luma_rms, luma_rms / y_rms, y_rms};
  }
  const auto& v = cache[key];
  for (auto _ : state) benchmark::DoNotOptimize(&v);
  state.SetLabel(codec::ColourModeName(mode));
  state.counters["wlf_bytes"] = v[0];
  state.counters["rgb_rms"] = v[1];
  state.counters["rgb_rel_rms"] = v[2];
  state.counters["luma_rms"] = v[3];
  state.counters["luma_rel_rms"] = v[4];
}

void BytesArgs(benchmark::internal::Benchmark* b) {
  b->ArgNames({"n", "rel_rms_permille", "channels"});
  // RGB at 64^4 is left out: three 64 MiB channels through two encodes and
  // two zfp searches per target would take most of the run's time budget.
  for (int p : {kPermilleFine, kPermilleMid, kPermilleCoarse}) {
    b->Args({32, p, 1});
    b->Args({32, p, 3});
    b->Args({64, p, 1});
  }
}

void ColourArgs(benchmark::internal::Benchmark* b) {
  b->ArgNames({"n", "rel_rms_permille", "mode"});
  for (int p : {kPermilleFine, kPermilleMid, kPermilleCoarse})
    for (codec::ColourMode m : {codec::ColourMode::kSeparate, codec::ColourMode::kJoint,
                                codec::ColourMode::kLumaOpponent, codec::ColourMode::kJointOpponent})
      b->Args({32, p, static_cast<int>(m)});
}

BENCHMARK(BM_Bytes_WlfVsZfp)->Apply(BytesArgs)->Iterations(1);
BENCHMARK(BM_Colour)->Apply(ColourArgs)->Iterations(1);

}  // namespace
}  // namespace nfp::bench
