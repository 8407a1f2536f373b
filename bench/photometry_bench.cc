// Illuminance maps from a .wlf against a dense-array baseline in the same
// run, and TM-25 rays against a standard-library sampler.
//
// BM_IlluminanceTree is nfp::photometry::NearFieldIlluminance: the angular
// image of each (u, v) cell from the tree's positional slices, then the
// quadrature. BM_IlluminanceDense is the baseline a user would write with a
// decoded field: CompressedLightField::Decode, then the same quadrature
// with every radiance read by quadrilinear interpolation of the dense array
// (render::EvalDense, the codec's point rule). Both on the balanced preset's
// 16x16x32x32 grid of a smooth, non-Lambertian opening, receivers 0.6 m
// below it; Arg is the receiver grid's side (256: the map); one
// thread each.
//
// BM_RaysAlias is nfp::photometry::RaySampler::SampleChunk (Walker's alias
// table over the cells, O(1) a ray) on the same field; BM_RaysDiscrete is
// the baseline a user would write with the standard library:
// std::discrete_distribution over the same cells' flux (a binary search of
// its CDF a ray), then the same sampling inside the cell. Both fill one
// chunk of 65536 rays in memory, one thread. BM_RayFile is the whole
// nfp::photometry::ExportRayFile (header, chunks, atomic write to /tmp) on
// one thread, so the file system's share shows. BM_RayFileAndZemax writes
// the Zemax binary source file of the same rays beside it in the same pass:
// against BM_RayFile, the second file's cost.
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <unistd.h>

#include "nfp/codec/codec.h"
#include "nfp/core/grid.h"
#include "nfp/core/patch.h"
#include "nfp/photometry/illuminance.h"
#include "nfp/photometry/rays.h"
#include "nfp/render/render.h"

namespace {

nfp::Patch Opening() {
  nfp::Patch p;
  p.origin = {-0.3, 0.15, 0.0};
  p.normal = -Eigen::Vector3d::UnitZ();
  p.width_m = 0.6;
  p.height_m = 0.3;
  return p;
}

const nfp::codec::CompressedLightField& Field() {
  static const nfp::codec::CompressedLightField field = [] {
    const nfp::GridShape shape = nfp::MakeGridShape(16, 16, 32, 32);
    nfp::LightField dense(shape, 1);
    for (int l = 0; l < 32; ++l)
      for (int k = 0; k < 32; ++k) {
        const double mx = (k + 0.5) / 16 - 1, my = (l + 0.5) / 16 - 1;
        const double r2 = mx * mx + my * my;
        for (int v = 0; v < 16; ++v)
          for (int u = 0; u < 16; ++u)
            dense.at(u, v, k, l) = r2 < 1 ? static_cast<float>(1000 * (1 + 0.5 * mx) * (1 - r2) * (1 + 0.2 * u / 16.0)) : 0.0f;
      }
    nfp::codec::EncodeOptions options;
    options.patch = Opening();
    options.budget = nfp::codec::Budget::RelativeRms(0.02);
    return nfp::codec::CompressedLightField::Encode(dense, options);
  }();
  return field;
}

nfp::photometry::ReceiverPlane Plane(int side) {
  nfp::photometry::ReceiverPlane plane;
  plane.origin = {-1.0, -1.0, -0.6};
  plane.width_m = plane.height_m = 2.0;
  plane.nx = plane.ny = side;
  return plane;
}

void BM_IlluminanceTree(benchmark::State& state) {
  const nfp::codec::CompressedLightField* patches[] = {&Field()};
  const std::string names[] = {"bench.wlf"};
  const auto points = Plane(static_cast<int>(state.range(0))).Points();
  nfp::photometry::IlluminanceOptions options;
  options.threads = 1;  // the baseline is single-threaded too
  for (auto _ : state) {
    const nfp::photometry::NearFieldIlluminance near_field(patches, names, options);
    benchmark::DoNotOptimize(near_field.At(points, Eigen::Vector3d::UnitZ()));
  }
  state.counters["receivers_per_s"] = benchmark::Counter(static_cast<double>(points.size()), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_IlluminanceDense(benchmark::State& state) {
  const auto points = Plane(static_cast<int>(state.range(0))).Points();
  const nfp::Patch patch = Opening();
  const int s = 2;  // the same midpoints per (u, v) cell as the tree's default
  for (auto _ : state) {
    const nfp::LightField dense = Field().Decode();
    const int nu = dense.shape().nu(), nv = dense.shape().nv();
    std::vector<double> out(points.size());
    const double da = patch.area_m2() / (double(nu) * nv * s * s);
    for (size_t i = 0; i < points.size(); ++i) {
      double sum = 0.0;
      for (int v = 0; v < nv * s; ++v)
        for (int u = 0; u < nu * s; ++u) {
          const double pu = (u + 0.5) / (nu * s), pv = (v + 0.5) / (nv * s);
          const Eigen::Vector3d r = points[i] - patch.PointAt(pu, pv);
          const double r2 = r.squaredNorm();
          const Eigen::Vector3d d = r / std::sqrt(r2);
          const double cos_out = d.dot(patch.normal), cos_in = d.z();
          if (cos_out <= 0 || cos_in >= 0) continue;
          float value = 0.0f;
          nfp::render::EvalDense(dense, {pu, pv, 0.5 * (d.dot(patch.tangent) + 1), 0.5 * (d.dot(patch.bitangent()) + 1)},
                                 nfp::codec::Interpolation::kQuadrilinear, &value);
          sum += value * cos_out * -cos_in / r2;
        }
      out[i] = sum * da;
    }
    benchmark::DoNotOptimize(out);
  }
  state.counters["receivers_per_s"] = benchmark::Counter(static_cast<double>(points.size()), benchmark::Counter::kIsIterationInvariantRate);
}

const nfp::photometry::RaySampler& Sampler() {
  static const nfp::codec::CompressedLightField* patches[] = {&Field()};
  static const std::string names[] = {"bench.wlf"};
  static const nfp::photometry::RaySampler sampler(patches, names);
  return sampler;
}

void BM_RaysAlias(benchmark::State& state) {
  const nfp::photometry::RaySampler& sampler = Sampler();
  std::vector<float> out(nfp::photometry::kRaysPerChunk * sampler.columns());
  uint64_t chunk = 0;
  for (auto _ : state) {
    sampler.SampleChunk(1, chunk++, nfp::photometry::kRaysPerChunk, 1e-6, out.data());
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["rays_per_s"] = benchmark::Counter(static_cast<double>(nfp::photometry::kRaysPerChunk),
                                                    benchmark::Counter::kIsIterationInvariantRate);
}

void BM_RaysDiscrete(benchmark::State& state) {
  const nfp::photometry::RaySampler& sampler = Sampler();
  std::vector<double> flux(sampler.cells());
  for (size_t i = 0; i < flux.size(); ++i) flux[i] = sampler.cell_flux_lm(i);
  std::discrete_distribution<uint64_t> pick(flux.begin(), flux.end());
  const nfp::Patch patch = Opening();
  const int n = 16, m = 32;  // the field's Nu = Nv and Nk = Nl
  std::vector<float> out(nfp::photometry::kRaysPerChunk * 7);
  std::mt19937_64 engine(1);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (auto _ : state) {
    for (size_t r = 0; r < nfp::photometry::kRaysPerChunk; ++r) {
      const uint64_t cell = pick(engine);
      const int u = static_cast<int>(cell % n), v = static_cast<int>(cell / n % n);
      const int k = static_cast<int>(cell / (n * n) % m), l = static_cast<int>(cell / (n * n * m));
      const Eigen::Vector3d p = patch.PointAt((u + uniform(engine)) / n, (v + uniform(engine)) / n);
      double mx = 0, my = 0;
      do {
        mx = 2 * (k + uniform(engine)) / m - 1;
        my = 2 * (l + uniform(engine)) / m - 1;
      } while (mx * mx + my * my >= 1);
      const Eigen::Vector3d d = mx * patch.tangent + my * patch.bitangent() + std::sqrt(1 - mx * mx - my * my) * patch.normal;
      float* ray = &out[r * 7];
      for (int i = 0; i < 3; ++i) {
        ray[i] = static_cast<float>(1000 * p[i]);
        ray[3 + i] = static_cast<float>(d[i]);
      }
      ray[6] = 1e-6f;
    }
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["rays_per_s"] = benchmark::Counter(static_cast<double>(nfp::photometry::kRaysPerChunk),
                                                    benchmark::Counter::kIsIterationInvariantRate);
}

void BM_RayFile(benchmark::State& state) {
  const nfp::codec::CompressedLightField* patches[] = {&Field()};
  const std::string names[] = {"bench.wlf"};
  nfp::photometry::RayExportOptions options;
  options.path = std::filesystem::temp_directory_path() / ("nfp_bench_" + std::to_string(::getpid()) + ".ray");
  options.rays = static_cast<uint64_t>(state.range(0));
  options.threads = 1;
  for (auto _ : state) benchmark::DoNotOptimize(nfp::photometry::ExportRayFile(patches, names, options));
  std::filesystem::remove(options.path);
  state.counters["rays_per_s"] =
      benchmark::Counter(static_cast<double>(options.rays), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_RayFileAndZemax(benchmark::State& state) {
  const nfp::codec::CompressedLightField* patches[] = {&Field()};
  const std::string names[] = {"bench.wlf"};
  nfp::photometry::RayExportOptions options;
  const std::string stem = (std::filesystem::temp_directory_path() / ("nfp_bench_" + std::to_string(::getpid()))).string();
  options.path = stem + ".ray";
  options.zemax_path = stem + ".dat";
  options.rays = static_cast<uint64_t>(state.range(0));
  options.threads = 1;
  for (auto _ : state) benchmark::DoNotOptimize(nfp::photometry::ExportRayFile(patches, names, options));
  std::filesystem::remove(options.path);
  std::filesystem::remove(options.zemax_path);
  state.counters["rays_per_s"] =
      benchmark::Counter(static_cast<double>(options.rays), benchmark::Counter::kIsIterationInvariantRate);
}

BENCHMARK(BM_RaysAlias)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RaysDiscrete)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RayFile)->Arg(1'000'000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RayFileAndZemax)->Arg(1'000'000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_IlluminanceTree)->Arg(64)->Arg(256)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_IlluminanceDense)->Arg(64)->Arg(256)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
