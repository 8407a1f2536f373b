#include "bench_fields.h"

#include <zfp.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "nfp/core/error.h"
#include "nfp/core/synthetic.h"

namespace nfp::bench {
namespace {

// Exponent range of the tolerance search, relative to log2(max |L|): at the
// top zfp keeps nothing, at the bottom it is far below any target here.
constexpr int kToleranceExponentsAboveMax = 2;
constexpr int kToleranceExponentsBelowMax = 40;

double MaxAbs(const LightField& field) {
  float m = 0.0f;
  for (float x : field.data()) m = std::max(m, std::abs(x));
  return m;
}

}  // namespace

GridShape CubeShape(int n) { return MakeGridShape(n, n, n, n); }

const LightField& LampField(int n, int channels) {
  static std::map<std::pair<int, int>, LightField> cache;
  auto it = cache.find({n, channels});
  if (it == cache.end()) it = cache.emplace(std::pair{n, channels}, BaffledLampLightField(CubeShape(n), channels)).first;
  return it->second;
}

ZfpMatch ZfpAtTolerance(const LightField& field, double tolerance) {
  const GridShape& s = field.shape();
  const size_t samples = static_cast<size_t>(field.samples());
  std::vector<float> input(samples), output(samples);
  ZfpMatch match;
  double squared_error = 0.0;
  for (int c = 0; c < field.channels(); ++c) {
    std::copy(field.channel(c).begin(), field.channel(c).end(), input.begin());
    zfp_field* in = zfp_field_4d(input.data(), zfp_type_float, s.nu(), s.nv(), s.nk(), s.nl());
    zfp_stream* zs = zfp_stream_open(nullptr);
    match.tolerance = zfp_stream_set_accuracy(zs, tolerance);
    std::vector<unsigned char> buffer(zfp_stream_maximum_size(zs, in));
    bitstream* bits = stream_open(buffer.data(), buffer.size());
    zfp_stream_set_bit_stream(zs, bits);
    zfp_stream_rewind(zs);
    const size_t bytes = zfp_compress(zs, in);
    NFP_CHECK(bytes > 0);
    match.bytes += bytes;
    zfp_field* out = zfp_field_4d(output.data(), zfp_type_float, s.nu(), s.nv(), s.nk(), s.nl());
    zfp_stream_rewind(zs);
    NFP_CHECK(zfp_decompress(zs, out) == bytes);
    for (size_t i = 0; i < samples; ++i) {
      const double d = double(output[i]) - input[i];
      squared_error += d * d;
    }
    zfp_field_free(out);
    stream_close(bits);
    zfp_stream_close(zs);
    zfp_field_free(in);
  }
  match.rms = std::sqrt(squared_error / (double(samples) * field.channels()));
  return match;
}

ZfpMatch ZfpForRms(const LightField& field, double target_rms) {
  const int top = static_cast<int>(std::ceil(std::log2(std::max(MaxAbs(field), 1e-30))));
  // Invariant: exponent lo meets the target, hi does not (or is the top).
  int lo = top - kToleranceExponentsBelowMax, hi = top + kToleranceExponentsAboveMax;
  ZfpMatch best = ZfpAtTolerance(field, std::ldexp(1.0, lo));
  NFP_CHECK(best.rms <= target_rms);
  ZfpMatch above = ZfpAtTolerance(field, std::ldexp(1.0, hi));
  while (hi - lo > 1) {
    const int mid = (lo + hi) / 2;
    ZfpMatch m = ZfpAtTolerance(field, std::ldexp(1.0, mid));
    if (m.rms <= target_rms) {
      lo = mid;
      best = m;
    } else {
      hi = mid;
      above = m;
    }
  }
  best.rms_above = above.rms;
  best.bytes_above = above.bytes;
  return best;
}

const LumaSetup& GetLumaSetup(int n) {
  static std::map<int, std::unique_ptr<LumaSetup>> cache;
  auto& slot = cache[n];
  if (slot) return *slot;
  auto setup = std::make_unique<LumaSetup>();
  setup->field = &LampField(n, 1);
  codec::EncodeOptions options;
  options.budget = codec::Budget::RelativeRms(kSpeedRelativeRms);
  options.quantization.kind = codec::Quantization::Kind::kAutoStep;
  setup->compressed = codec::CompressedLightField::Encode(*setup->field, options);
  setup->tree_rms = RmsDifference(setup->compressed.Decode(), *setup->field);

  setup->zfp_match = ZfpForRms(*setup->field, setup->tree_rms);
  const GridShape& s = setup->field->shape();
  setup->zfp = std::make_unique<zfp::const_array4<float>>(
      s.nu(), s.nv(), s.nk(), s.nl(), zfp_config_accuracy(setup->zfp_match.tolerance),
      setup->field->data().data());  // cache_size 0: zfp's default
  std::vector<float> decoded(static_cast<size_t>(s.samples()));
  setup->zfp->get(decoded.data());
  double e = 0.0;
  for (size_t i = 0; i < decoded.size(); ++i) {
    const double d = double(decoded[i]) - setup->field->data()[i];
    e += d * d;
  }
  setup->zfp_array_rms = std::sqrt(e / double(decoded.size()));

  std::mt19937_64 rng(kPointSeed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  setup->points.resize(4 * kPointsPerBatch);
  for (float& x : setup->points) x = unit(rng);
  slot = std::move(setup);
  return *slot;
}

}  // namespace nfp::bench
