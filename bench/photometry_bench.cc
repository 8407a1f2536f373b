// Illuminance maps from a .wlf against a dense-array baseline in the same run.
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
#include <benchmark/benchmark.h>

#include <cmath>

#include "nfp/codec/codec.h"
#include "nfp/core/grid.h"
#include "nfp/core/patch.h"
#include "nfp/photometry/illuminance.h"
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

BENCHMARK(BM_IlluminanceTree)->Arg(64)->Arg(256)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_IlluminanceDense)->Arg(64)->Arg(256)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
