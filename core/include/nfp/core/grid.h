// The 4D light-field grid L(u, v, kappa, lambda) and its dense storage.
//
// Axes follow the paper's order (u, v, kappa, lambda); each size is a power of
// two. A sample is the average of L over its cell. Dense storage is planar by
// channel and `u` fastest within a channel:
//   index = ((l * Nk + k) * Nv + v) * Nu + u     (see docs/design.md)
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace nfp {

enum Axis : int { kAxisU = 0, kAxisV = 1, kAxisKappa = 2, kAxisLambda = 3 };
inline constexpr int kNumAxes = 4;
inline constexpr int kMaxChannels = 4;
// Limits that keep declared sizes from files sane before anything is allocated.
inline constexpr int kMaxAxisLog2 = 12;          // 4096 samples along one axis
inline constexpr int kMaxSamplesLog2 = 28;       // 2^28 samples per channel (1 GiB of float)

struct GridShape {
  std::array<int, kNumAxes> size = {1, 1, 1, 1};  // Nu, Nv, Nk, Nl

  int nu() const { return size[kAxisU]; }
  int nv() const { return size[kAxisV]; }
  int nk() const { return size[kAxisKappa]; }
  int nl() const { return size[kAxisLambda]; }
  int64_t samples() const {
    return int64_t{size[0]} * size[1] * size[2] * size[3];
  }
  // log2 of each size; the shape must be valid.
  std::array<int, kNumAxes> log2() const;
  int64_t Index(int u, int v, int k, int l) const {
    return ((int64_t{l} * size[2] + k) * size[1] + v) * size[0] + u;
  }
  std::string ToString() const;  // "32x32x16x16"
  bool operator==(const GridShape&) const = default;
};

// Throws nfp::Error (naming `field`) unless every size is a power of two in
// [1, 2^kMaxAxisLog2] and the sample count is at most 2^kMaxSamplesLog2.
void ValidateGridShape(const GridShape& shape, const std::string& field = "grid");
GridShape MakeGridShape(int nu, int nv, int nk, int nl);  // validated

// A dense multi-channel light field: `channels` planes of `shape.samples()`
// floats each. Radiance per channel; for RGB, luminance Y is in cd/m^2.
class LightField {
 public:
  LightField() = default;
  LightField(const GridShape& shape, int channels);  // zero-filled, validated
  // `data` already in this layout (channel planes of shape.samples()), taken without a copy.
  LightField(const GridShape& shape, int channels, std::vector<float> data);

  const GridShape& shape() const { return shape_; }
  int channels() const { return channels_; }
  int64_t samples() const { return shape_.samples(); }
  std::span<float> channel(int c);
  std::span<const float> channel(int c) const;
  std::vector<float>& data() { return data_; }
  const std::vector<float>& data() const { return data_; }
  float& at(int u, int v, int k, int l, int c = 0) {
    return data_[c * shape_.samples() + shape_.Index(u, v, k, l)];
  }
  float at(int u, int v, int k, int l, int c = 0) const {
    return data_[c * shape_.samples() + shape_.Index(u, v, k, l)];
  }

  // Root mean square over all samples and channels, accumulated in double.
  double Rms() const;
  // Throws nfp::Error naming `what` and the first offending index if any sample is NaN or Inf.
  void CheckFinite(const std::string& what) const;

 private:
  GridShape shape_;
  int channels_ = 0;
  std::vector<float> data_;
};

// RMS of the difference of two light fields of equal shape and channels.
double RmsDifference(const LightField& a, const LightField& b);

// Luminance weights of linear Rec. 709 RGB: Y = 0.2126 R + 0.7152 G + 0.0722 B.
inline constexpr std::array<double, 3> kLuminanceWeights = {0.2126, 0.7152, 0.0722};

// Y of linear Rec. 709 RGB: the one place the weighted sum is written, in
// this order, so every module's luminance agrees to the bit.
inline double Luminance(double r, double g, double b) {
  return kLuminanceWeights[0] * r + kLuminanceWeights[1] * g + kLuminanceWeights[2] * b;
}

}  // namespace nfp
