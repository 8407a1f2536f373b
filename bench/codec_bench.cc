// Speed of the codec's read paths and encoder, each against its baseline in
// the same run: point evaluation and slices against the dense array (the
// floor) and zfp's const_array4 at the same measured RMS (the competitor);
// encoding against the forward Haar transform alone.
//
// Fields are the one-channel baffled lamp at n^4 (bench_fields.h). Timed
// loops exclude setup; the first use of a size builds its inputs.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "bench_fields.h"
#include "nfp/codec/internal/haar.h"
#include "nfp/codec/slice.h"

namespace nfp::bench {
namespace {

// The fixed slice: a direction and a patch point inside the lamp's
// direction disk, off the Haar cell boundaries at every size used.
constexpr double kSliceKappa = 0.40, kSliceLambda = 0.55;
constexpr double kSliceU = 0.40, kSliceV = 0.55;

int CellOf(float q, int n) { return std::min(n - 1, static_cast<int>(q * static_cast<float>(n))); }

void SetPointCounters(benchmark::State& state, const LumaSetup& s) {
  state.SetItemsProcessed(state.iterations() * kPointsPerBatch);
  state.counters["rms"] = s.tree_rms;
}

void SetZfpCounters(benchmark::State& state, const LumaSetup& s) {
  state.counters["rms"] = s.zfp_array_rms;
  state.counters["zfp_tolerance"] = s.zfp_match.tolerance;
  state.counters["cache_bytes"] = double(s.zfp->cache_size());
  state.counters["zfp_array_bytes"] = double(s.zfp->size_bytes());
}

// ---- Point evaluation: kPointsPerBatch seeded random points per iteration.

void BM_PointEval_Tree(benchmark::State& state) {
  const LumaSetup& s = GetLumaSetup(static_cast<int>(state.range(0)));
  const codec::CoefficientTree& tree = s.compressed.trees()[0];
  std::vector<float> out(kPointsPerBatch);
  for (auto _ : state) {
    tree.EvalBatch(s.points, codec::Interpolation::kNearest, out);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  SetPointCounters(state, s);
  state.counters["tree_nodes"] = double(tree.nodes());
}

void BM_PointEval_Dense(benchmark::State& state) {
  const LumaSetup& s = GetLumaSetup(static_cast<int>(state.range(0)));
  const LightField& f = *s.field;
  const GridShape& g = f.shape();
  const float* data = f.data().data();
  std::vector<float> out(kPointsPerBatch);
  for (auto _ : state) {
    for (int i = 0; i < kPointsPerBatch; ++i) {
      const float* q = &s.points[4 * i];
      out[i] = data[g.Index(CellOf(q[0], g.nu()), CellOf(q[1], g.nv()), CellOf(q[2], g.nk()),
                            CellOf(q[3], g.nl()))];
    }
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * kPointsPerBatch);
  state.counters["rms"] = 0.0;
  // Points where the lamp is zero (outside the direction disk): the tree's walk stops early there.
  state.counters["zero_fraction"] =
      double(std::count(out.begin(), out.end(), 0.0f)) / kPointsPerBatch;
}

void BM_PointEval_ZfpConstArray4(benchmark::State& state) {
  const LumaSetup& s = GetLumaSetup(static_cast<int>(state.range(0)));
  const zfp::const_array4<float>& a = *s.zfp;
  const GridShape& g = s.field->shape();
  std::vector<float> out(kPointsPerBatch);
  for (auto _ : state) {
    for (int i = 0; i < kPointsPerBatch; ++i) {
      const float* q = &s.points[4 * i];
      out[i] = a(CellOf(q[0], g.nu()), CellOf(q[1], g.nv()), CellOf(q[2], g.nk()), CellOf(q[3], g.nl()));
    }
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * kPointsPerBatch);
  SetZfpCounters(state, s);
}

void BM_PointEval_TreeQuadrilinear(benchmark::State& state) {
  const LumaSetup& s = GetLumaSetup(static_cast<int>(state.range(0)));
  const codec::CoefficientTree& tree = s.compressed.trees()[0];
  std::vector<float> out(kPointsPerBatch);
  for (auto _ : state) {
    tree.EvalBatch(s.points, codec::Interpolation::kQuadrilinear, out);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  SetPointCounters(state, s);
}

// The baseline of the quadrilinear tree: the same 16-corner blend on the dense array.
void BM_PointEval_DenseQuadrilinear(benchmark::State& state) {
  const LumaSetup& s = GetLumaSetup(static_cast<int>(state.range(0)));
  const LightField& f = *s.field;
  const GridShape& g = f.shape();
  const float* data = f.data().data();
  std::vector<float> out(kPointsPerBatch);
  for (auto _ : state) {
    for (int i = 0; i < kPointsPerBatch; ++i) {
      const float* q = &s.points[4 * i];
      std::array<int, 4> lo{}, hi{};
      std::array<double, 4> t{};
      for (int a = 0; a < kNumAxes; ++a) {
        const double x = double(q[a]) * g.size[a] - 0.5;
        const int i0 = static_cast<int>(std::floor(x));
        t[a] = x - i0;
        lo[a] = std::clamp(i0, 0, g.size[a] - 1);
        hi[a] = std::clamp(i0 + 1, 0, g.size[a] - 1);
      }
      double acc = 0.0;
      for (unsigned corner = 0; corner < 16; ++corner) {
        double w = 1.0;
        std::array<int, 4> c{};
        for (int a = 0; a < kNumAxes; ++a) {
          const bool up = (corner >> a) & 1u;
          w *= up ? t[a] : 1.0 - t[a];
          c[a] = up ? hi[a] : lo[a];
        }
        acc += w * data[g.Index(c[0], c[1], c[2], c[3])];
      }
      out[i] = static_cast<float>(acc);
    }
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * kPointsPerBatch);
  state.counters["rms"] = 0.0;
}

// ---- Slices: one full-resolution slice per iteration, returned as a fresh
// Image like the codec's own slice functions.

void SetSliceCounters(benchmark::State& state, const codec::Image& image) {
  state.SetItemsProcessed(state.iterations() * image.width * image.height);
  state.counters["pixels"] = double(image.width) * image.height;
}

void BM_Slice_Tree_Directional(benchmark::State& state) {
  const LumaSetup& s = GetLumaSetup(static_cast<int>(state.range(0)));
  const codec::CoefficientTree& tree = s.compressed.trees()[0];
  codec::Image image;
  for (auto _ : state) {
    image = codec::DirectionalSlice(tree, kSliceKappa, kSliceLambda);
    benchmark::DoNotOptimize(image.data.data());
  }
  SetSliceCounters(state, image);
}

void BM_Slice_Tree_Positional(benchmark::State& state) {
  const LumaSetup& s = GetLumaSetup(static_cast<int>(state.range(0)));
  const codec::CoefficientTree& tree = s.compressed.trees()[0];
  codec::Image image;
  for (auto _ : state) {
    image = codec::PositionalSlice(tree, kSliceU, kSliceV);
    benchmark::DoNotOptimize(image.data.data());
  }
  SetSliceCounters(state, image);
}

codec::Image NewImage(int width, int height) {
  return codec::Image{width, height, 1, std::vector<float>(static_cast<size_t>(width) * height)};
}

void BM_Slice_DenseCopy_Directional(benchmark::State& state) {
  const LumaSetup& s = GetLumaSetup(static_cast<int>(state.range(0)));
  const LightField& f = *s.field;
  const GridShape& g = f.shape();
  const int k = CellOf(float(kSliceKappa), g.nk()), l = CellOf(float(kSliceLambda), g.nl());
  codec::Image image;
  for (auto _ : state) {
    image = NewImage(g.nu(), g.nv());
    // The (u, v) plane at fixed (kappa, lambda) is contiguous in the dense layout.
    std::memcpy(image.data.data(), &f.data()[g.Index(0, 0, k, l)], image.data.size() * sizeof(float));
    benchmark::DoNotOptimize(image.data.data());
  }
  SetSliceCounters(state, image);
}

void BM_Slice_DenseCopy_Positional(benchmark::State& state) {
  const LumaSetup& s = GetLumaSetup(static_cast<int>(state.range(0)));
  const LightField& f = *s.field;
  const GridShape& g = f.shape();
  const int u = CellOf(float(kSliceU), g.nu()), v = CellOf(float(kSliceV), g.nv());
  codec::Image image;
  for (auto _ : state) {
    image = NewImage(g.nk(), g.nl());
    for (int l = 0; l < g.nl(); ++l)
      for (int k = 0; k < g.nk(); ++k) image.data[size_t(l) * g.nk() + k] = f.at(u, v, k, l);
    benchmark::DoNotOptimize(image.data.data());
  }
  SetSliceCounters(state, image);
}

// zfp's cache is cleared before each slice: a viewer moving through
// directions does not find the previous slice's blocks there.
void BM_Slice_Zfp_Directional(benchmark::State& state) {
  const LumaSetup& s = GetLumaSetup(static_cast<int>(state.range(0)));
  const zfp::const_array4<float>& a = *s.zfp;
  const GridShape& g = s.field->shape();
  const int k = CellOf(float(kSliceKappa), g.nk()), l = CellOf(float(kSliceLambda), g.nl());
  codec::Image image;
  for (auto _ : state) {
    a.clear_cache();
    image = NewImage(g.nu(), g.nv());
    for (int v = 0; v < g.nv(); ++v)
      for (int u = 0; u < g.nu(); ++u) image.data[size_t(v) * g.nu() + u] = a(u, v, k, l);
    benchmark::DoNotOptimize(image.data.data());
  }
  SetSliceCounters(state, image);
  SetZfpCounters(state, s);
}

void BM_Slice_Zfp_Positional(benchmark::State& state) {
  const LumaSetup& s = GetLumaSetup(static_cast<int>(state.range(0)));
  const zfp::const_array4<float>& a = *s.zfp;
  const GridShape& g = s.field->shape();
  const int u = CellOf(float(kSliceU), g.nu()), v = CellOf(float(kSliceV), g.nv());
  codec::Image image;
  for (auto _ : state) {
    a.clear_cache();
    image = NewImage(g.nk(), g.nl());
    for (int l = 0; l < g.nl(); ++l)
      for (int k = 0; k < g.nk(); ++k) image.data[size_t(l) * g.nk() + k] = a(u, v, k, l);
    benchmark::DoNotOptimize(image.data.data());
  }
  SetSliceCounters(state, image);
  SetZfpCounters(state, s);
}

// ---- Encoding against its first stage, the forward transform.

void BM_Encode(benchmark::State& state) {
  const LightField& f = LampField(static_cast<int>(state.range(0)), 1);
  codec::EncodeOptions options;
  options.budget = codec::Budget::RelativeRms(kSpeedRelativeRms);
  options.quantization.kind = codec::Quantization::Kind::kAutoStep;
  for (auto _ : state) {
    codec::CompressedLightField c = codec::CompressedLightField::Encode(f, options);
    benchmark::DoNotOptimize(&c);
  }
  state.SetItemsProcessed(state.iterations() * f.samples());
}

// The transform's cost does not depend on the values, so the same buffer is
// transformed again each iteration (orthonormal: it cannot overflow).
void BM_ForwardHaar(benchmark::State& state) {
  const LightField& f = LampField(static_cast<int>(state.range(0)), 1);
  std::vector<float> data = f.data();
  for (auto _ : state) {
    codec::ForwardHaar(f.shape(), data);
    benchmark::DoNotOptimize(data.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * f.samples());
}

// Sizes n of the n^4 sweeps. 64^4 is 16.8 M samples (64 MiB per channel).
#define NFP_SIZES Arg(16)->Arg(32)->Arg(64)

BENCHMARK(BM_PointEval_Tree)->NFP_SIZES;
BENCHMARK(BM_PointEval_Dense)->NFP_SIZES;
BENCHMARK(BM_PointEval_ZfpConstArray4)->NFP_SIZES;
BENCHMARK(BM_PointEval_TreeQuadrilinear)->NFP_SIZES;
BENCHMARK(BM_PointEval_DenseQuadrilinear)->NFP_SIZES;
BENCHMARK(BM_Slice_Tree_Directional)->NFP_SIZES;
BENCHMARK(BM_Slice_DenseCopy_Directional)->NFP_SIZES;
BENCHMARK(BM_Slice_Zfp_Directional)->NFP_SIZES;
BENCHMARK(BM_Slice_Tree_Positional)->NFP_SIZES;
BENCHMARK(BM_Slice_DenseCopy_Positional)->NFP_SIZES;
BENCHMARK(BM_Slice_Zfp_Positional)->NFP_SIZES;
BENCHMARK(BM_Encode)->NFP_SIZES->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ForwardHaar)->NFP_SIZES->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace nfp::bench
