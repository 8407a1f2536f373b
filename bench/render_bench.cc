// render::RenderView's two ways of evaluating a compressed field, in the same
// run: walking the tree for every ray (BM_RenderTree, the baseline:
// max_decode_bytes = 0), and decoding it once per call and reading the dense
// array (BM_RenderDecoded, what `nfp render` does for grids that fit). The
// viewer decodes once per file and renders from the decode
// (BM_RenderPreDecoded); BM_Decode is that decode alone. A 512 x 512 view,
// 20 degrees off the normal, of the baffled lamp at the demo's grid
// (16x16x32x32, one channel) and at the paper's 32^4, encoded at 5 % relative
// RMS; the second argument is the thread count.
#include <benchmark/benchmark.h>

#include <map>
#include <utility>

#include "nfp/codec/codec.h"
#include "nfp/core/grid.h"
#include "nfp/core/synthetic.h"
#include "nfp/render/render.h"

namespace {

constexpr int kViewSide_px = 512;
constexpr double kRelativeRms = 0.05;

nfp::GridShape Shape(int n) {
  // 16: the demo's 16x16x32x32; otherwise n^4.
  return n == 16 ? nfp::MakeGridShape(16, 16, 32, 32) : nfp::MakeGridShape(n, n, n, n);
}

const nfp::codec::CompressedLightField& Field(int n) {
  static std::map<int, nfp::codec::CompressedLightField> cache;
  auto it = cache.find(n);
  if (it == cache.end()) {
    nfp::codec::EncodeOptions options;
    options.patch = nfp::BaffledLampPatch();
    options.budget = nfp::codec::Budget::RelativeRms(kRelativeRms);
    it = cache.emplace(n, nfp::codec::CompressedLightField::Encode(nfp::BaffledLampLightField(Shape(n), 1), options))
             .first;
  }
  return it->second;
}

nfp::render::LookAtCamera Camera(const nfp::Patch& patch) {
  return nfp::render::MakePatchCamera(patch, 20.0, 30.0, 40.0, kViewSide_px, kViewSide_px);
}

void Render(benchmark::State& state, uint64_t max_decode_bytes, bool pre_decoded) {
  const nfp::codec::CompressedLightField& field = Field(static_cast<int>(state.range(0)));
  const nfp::render::LookAtCamera camera = Camera(field.patch());
  nfp::render::RenderOptions options;
  options.threads = static_cast<int>(state.range(1));
  options.max_decode_bytes = max_decode_bytes;
  const nfp::LightField decoded = pre_decoded ? field.Decode() : nfp::LightField();
  const nfp::render::PatchField one = pre_decoded
                                          ? nfp::render::PatchField{.patch = &field.patch(), .dense = &decoded}
                                          : nfp::render::PatchField{.patch = &field.patch(), .compressed = &field};
  for (auto _ : state) {
    nfp::render::View view =
        nfp::render::RenderView(std::span(&one, 1), camera.intrinsics, camera.camera_from_luminaire, options);
    benchmark::DoNotOptimize(view.radiance.data.data());
  }
  state.SetItemsProcessed(state.iterations() * kViewSide_px * kViewSide_px);
}

void BM_RenderTree(benchmark::State& state) { Render(state, 0, false); }
void BM_RenderDecoded(benchmark::State& state) { Render(state, nfp::render::RenderOptions{}.max_decode_bytes, false); }
void BM_RenderPreDecoded(benchmark::State& state) { Render(state, 0, true); }

void BM_Decode(benchmark::State& state) {
  const nfp::codec::CompressedLightField& field = Field(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    nfp::LightField dense = field.Decode();
    benchmark::DoNotOptimize(dense.data().data());
  }
  state.SetItemsProcessed(state.iterations() * field.shape().samples());
}

void Args(benchmark::internal::Benchmark* b) {
  for (int n : {16, 32})
    for (int threads : {1, 2}) b->Args({n, threads});
  b->Unit(benchmark::kMillisecond)->UseRealTime();
}

BENCHMARK(BM_RenderTree)->Apply(Args);
BENCHMARK(BM_RenderDecoded)->Apply(Args);
BENCHMARK(BM_RenderPreDecoded)->Apply(Args);
BENCHMARK(BM_Decode)->Args({16, 1})->Args({32, 1})->Unit(benchmark::kMillisecond);

}  // namespace
