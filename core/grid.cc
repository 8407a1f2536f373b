#include "nfp/core/grid.h"

#include <bit>
#include <cmath>

#include "nfp/core/error.h"

namespace nfp {

std::array<int, kNumAxes> GridShape::log2() const {
  std::array<int, kNumAxes> out{};
  for (int a = 0; a < kNumAxes; ++a) out[a] = std::countr_zero(static_cast<unsigned>(size[a]));
  return out;
}

std::string GridShape::ToString() const {
  return std::to_string(size[0]) + "x" + std::to_string(size[1]) + "x" + std::to_string(size[2]) +
         "x" + std::to_string(size[3]);
}

void ValidateGridShape(const GridShape& shape, const std::string& field) {
  static constexpr const char* kAxisNames[] = {"nu", "nv", "nk", "nl"};
  int total_log2 = 0;
  for (int a = 0; a < kNumAxes; ++a) {
    const int n = shape.size[a];
    if (n < 1 || n > (1 << kMaxAxisLog2) || !std::has_single_bit(static_cast<unsigned>(n))) {
      throw Error({.field = field + "." + kAxisNames[a],
                   .value = std::to_string(n),
                   .rule = "must be a power of two in [1, " + std::to_string(1 << kMaxAxisLog2) + "]"});
    }
    total_log2 += std::countr_zero(static_cast<unsigned>(n));
  }
  if (total_log2 > kMaxSamplesLog2) {
    throw Error({.field = field,
                 .value = shape.ToString(),
                 .rule = "more than 2^" + std::to_string(kMaxSamplesLog2) + " samples"});
  }
}

GridShape MakeGridShape(int nu, int nv, int nk, int nl) {
  GridShape shape{{nu, nv, nk, nl}};
  ValidateGridShape(shape);
  return shape;
}

LightField::LightField(const GridShape& shape, int channels) : shape_(shape), channels_(channels) {
  ValidateGridShape(shape);
  if (channels < 1 || channels > kMaxChannels) {
    throw Error({.field = "channels", .value = std::to_string(channels), .rule = "must be in [1, 4]"});
  }
  data_.assign(static_cast<size_t>(shape.samples()) * channels, 0.0f);
}

LightField::LightField(const GridShape& shape, int channels, std::vector<float> data) : shape_(shape), channels_(channels) {
  ValidateGridShape(shape);
  NFP_CHECK(channels >= 1 && channels <= kMaxChannels);
  NFP_CHECK(data.size() == static_cast<size_t>(shape.samples()) * channels);
  data_ = std::move(data);
}

std::span<float> LightField::channel(int c) {
  NFP_CHECK(c >= 0 && c < channels_);
  return {data_.data() + c * shape_.samples(), static_cast<size_t>(shape_.samples())};
}

std::span<const float> LightField::channel(int c) const {
  NFP_CHECK(c >= 0 && c < channels_);
  return {data_.data() + c * shape_.samples(), static_cast<size_t>(shape_.samples())};
}

double LightField::Rms() const {
  if (data_.empty()) return 0.0;
  double sum = 0.0;
  for (float x : data_) sum += double{x} * x;
  return std::sqrt(sum / static_cast<double>(data_.size()));
}

void LightField::CheckFinite(const std::string& what) const {
  for (size_t i = 0; i < data_.size(); ++i) {
    if (!std::isfinite(data_[i])) {
      const int64_t n = shape_.samples();
      int64_t s = static_cast<int64_t>(i) % n;
      const int c = static_cast<int>(static_cast<int64_t>(i) / n);
      const int u = static_cast<int>(s % shape_.nu()); s /= shape_.nu();
      const int v = static_cast<int>(s % shape_.nv()); s /= shape_.nv();
      const int k = static_cast<int>(s % shape_.nk()); s /= shape_.nk();
      const int l = static_cast<int>(s);
      throw Error({.file = what,
                   .field = "sample (u=" + std::to_string(u) + ", v=" + std::to_string(v) +
                            ", kappa=" + std::to_string(k) + ", lambda=" + std::to_string(l) +
                            ", channel=" + std::to_string(c) + ")",
                   .value = std::isnan(data_[i]) ? "NaN" : "Inf",
                   .rule = "light-field samples must be finite"});
    }
  }
}

double RmsDifference(const LightField& a, const LightField& b) {
  NFP_CHECK(a.shape() == b.shape());
  NFP_CHECK_EQ(a.channels(), b.channels());
  double sum = 0.0;
  for (size_t i = 0; i < a.data().size(); ++i) {
    const double d = double{a.data()[i]} - b.data()[i];
    sum += d * d;
  }
  return a.data().empty() ? 0.0 : std::sqrt(sum / static_cast<double>(a.data().size()));
}

}  // namespace nfp
