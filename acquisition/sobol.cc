#include "nfp/acquisition/sobol.h"

namespace nfp::acquisition {
namespace {

// Direction numbers v_k (k = 1..32) of one dimension, from the primitive
// polynomial of degree s with inner coefficients a and initial m_1..m_s
// (Joe & Kuo's recurrence: v_k = v_{k-s} ^ (v_{k-s} >> s) ^ sum_j a_j v_{k-j}).
struct Directions {
  std::array<uint32_t, 32> v{};
};

constexpr Directions MakeDirections(int s, uint32_t a, std::array<uint32_t, 5> m) {
  Directions d;
  for (int k = 0; k < 32; ++k) {
    if (k < s) {
      d.v[k] = m[k] << (31 - k);
    } else {
      uint32_t x = d.v[k - s] ^ (d.v[k - s] >> s);
      for (int j = 1; j < s; ++j) {
        if ((a >> (s - 1 - j)) & 1u) x ^= d.v[k - j];
      }
      d.v[k] = x;
    }
  }
  return d;
}

constexpr Directions VanDerCorput() {
  Directions d;
  for (int k = 0; k < 32; ++k) d.v[k] = 1u << (31 - k);
  return d;
}

// new-joe-kuo-6.21201, lines d = 2 to 8: (s, a, m_i) = (1, 0, 1), (2, 1, 1 3),
// (3, 1, 1 3 1), (3, 2, 1 1 1), (4, 1, 1 1 3 3), (4, 4, 1 3 5 13), (5, 2, 1 1 5 5 17).
constexpr std::array<Directions, kSobolDimensions> kDirections{
    VanDerCorput(),
    MakeDirections(1, 0, {1}),
    MakeDirections(2, 1, {1, 3}),
    MakeDirections(3, 1, {1, 3, 1}),
    MakeDirections(3, 2, {1, 1, 1}),
    MakeDirections(4, 1, {1, 1, 3, 3}),
    MakeDirections(4, 4, {1, 3, 5, 13}),
    MakeDirections(5, 2, {1, 1, 5, 5, 17})};

uint32_t ReverseBits(uint32_t x) {
  x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
  x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
  x = ((x >> 4) & 0x0f0f0f0fu) | ((x & 0x0f0f0f0fu) << 4);
  x = ((x >> 8) & 0x00ff00ffu) | ((x & 0x00ff00ffu) << 8);
  return (x >> 16) | (x << 16);
}

uint64_t SplitMix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

}  // namespace

std::array<uint32_t, kSobolDimensions> SobolPoint32(uint32_t index) {
  const uint32_t gray = index ^ (index >> 1);
  std::array<uint32_t, kSobolDimensions> x{};
  for (int k = 0; k < 32; ++k) {
    if ((gray >> k) & 1u) {
      for (int d = 0; d < kSobolDimensions; ++d) x[d] ^= kDirections[d].v[k];
    }
  }
  return x;
}

uint32_t OwenScramble(uint32_t x, uint32_t seed) {
  // Laine-Karras style hash on the reversed bits: bit i of the result then
  // depends only on bits above it in x, which is what nesting requires.
  x = ReverseBits(x);
  x += seed;
  x ^= x * 0x6c50b47cu;
  x ^= x * 0xb82f1e52u;
  x ^= x * 0xc7afe638u;
  x ^= x * 0x8d22f6e6u;
  return ReverseBits(x);
}

std::array<double, kSobolDimensions> ScrambledSobol(uint32_t index, uint64_t seed) {
  const std::array<uint32_t, kSobolDimensions> x = SobolPoint32(index);
  std::array<double, kSobolDimensions> out{};
  for (int d = 0; d < kSobolDimensions; ++d) {
    const auto dim_seed = static_cast<uint32_t>(SplitMix64(seed * kSobolDimensions + static_cast<uint64_t>(d)) >> 32);
    out[d] = static_cast<double>(OwenScramble(x[d], dim_seed)) * 0x1p-32;
  }
  return out;
}

}  // namespace nfp::acquisition
