// Writes the seed corpus of the .wlf reader fuzzer: a few small valid files
// covering each colour mode, float32 and quantized values, and unequal axes.
// Usage: make_wlf_corpus DIR   (the committed corpus is fuzz/corpus/)
#include <cstdio>
#include <filesystem>
#include <string>

#include "nfp/codec/wlf.h"
#include "nfp/core/error.h"
#include "nfp/core/synthetic.h"

namespace {

struct Seed {
  const char* name;
  nfp::GridShape shape;
  int channels;
  nfp::codec::ColourMode colour;
  nfp::codec::Quantization::Kind quantization;
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s DIR\n", argv[0]);
    return 2;
  }
  using nfp::codec::ColourMode;
  using QKind = nfp::codec::Quantization::Kind;
  const Seed seeds[] = {
      {"grey_2x2x2x2_float.wlf", nfp::MakeGridShape(2, 2, 2, 2), 1, ColourMode::kSeparate, QKind::kNone},
      {"rgb_4x4x4x4_opponent_bits.wlf", nfp::MakeGridShape(4, 4, 4, 4), 3, ColourMode::kLumaOpponent,
       QKind::kBitsPerLevel},
      {"rgb_8x4x2x1_joint_float.wlf", nfp::MakeGridShape(8, 4, 2, 1), 3, ColourMode::kJoint, QKind::kNone},
      {"grey_4x4x4x4_separate_step.wlf", nfp::MakeGridShape(4, 4, 4, 4), 1, ColourMode::kSeparate,
       QKind::kStep},
      {"rgba_2x4x2x2_separate_bits.wlf", nfp::MakeGridShape(2, 4, 2, 2), 4, ColourMode::kSeparate,
       QKind::kBitsPerLevel},
  };
  try {
    std::filesystem::create_directories(argv[1]);
    for (const Seed& s : seeds) {
      nfp::codec::EncodeOptions options;
      options.colour = s.colour;
      options.quantization.kind = s.quantization;
      options.quantization.step = 0.01;
      options.patch = nfp::BaffledLampPatch();
      const nfp::LightField field = s.channels == 4
                                        ? nfp::RandomLightField(s.shape, 4, 5)
                                        : nfp::BaffledLampLightField(s.shape, s.channels);
      const auto path = std::filesystem::path(argv[1]) / s.name;
      const uint64_t bytes =
          nfp::codec::WriteWlf(path, nfp::codec::CompressedLightField::Encode(field, options));
      std::printf("%s: %llu bytes\n", path.string().c_str(), static_cast<unsigned long long>(bytes));
    }
  } catch (const nfp::Error& e) {
    std::fprintf(stderr, "make_wlf_corpus: %s\n", e.what());
    return 1;
  }
  return 0;
}
