// Ray tracer speed: full radiance per camera ray (bounces, next-event
// estimation) against bare closest-hit queries on the same rays, the floor
// any renderer of the scene pays. Rays/s counts every ray traced.
// BM_LampTruth times the lamp's true light field (16 samples per cell, 2
// threads: the truth tracer test's case, whose time is measured here and not
// asserted there); its rays/s compares with BM_Radiance's on the lamp.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <map>
#include <string>

#include "nfp/acquisition/light_field.h"
#include "nfp/acquisition/render.h"
#include "nfp/acquisition/scene.h"
#include "nfp/acquisition/tracer.h"

namespace nfp::acquisition {
namespace {

const char* const kScenes[] = {"spheres", "lamp", "room"};

struct Setup {
  Scene scene;
  std::unique_ptr<Tracer> tracer;
  std::vector<Ray> rays;
};

// 64 x 48 camera rays from where the scene's first patch is seen head-on at 1 m
// (the luminaire fills most of the view, as at a gantry position).
const Setup& GetSetup(int index) {
  static std::map<int, Setup> cache;
  auto it = cache.find(index);
  if (it != cache.end()) return it->second;
  Setup& s = cache[index];
  s.scene = LoadScene(std::filesystem::path(NFP_SCENES_DIR) / (std::string(kScenes[index]) + ".yaml"));
  s.tracer = std::make_unique<Tracer>(s.scene);
  const Patch& patch = s.scene.patches.at(0);
  const Eigen::Vector3d centre = patch.PointAt(0.5, 0.5);
  const Eigen::Vector3d eye = centre + 1.0 * patch.normal;
  CameraIntrinsics camera;
  camera.width_px = 64;
  camera.height_px = 48;
  camera.fx = camera.fy = 70;
  camera.cx = 31.5;
  camera.cy = 23.5;
  const PixelRays pixel_rays(camera, 1, 1);
  // Camera z along -normal (looking at the patch), x along the patch tangent.
  Eigen::Matrix3d luminaire_from_camera;
  luminaire_from_camera.col(2) = -patch.normal;
  luminaire_from_camera.col(0) = patch.tangent;
  luminaire_from_camera.col(1) = luminaire_from_camera.col(2).cross(luminaire_from_camera.col(0));
  for (int y = 0; y < camera.height_px; ++y)
    for (int x = 0; x < camera.width_px; ++x)
      s.rays.push_back({eye, luminaire_from_camera * pixel_rays.ray(x, y, 0).cast<double>()});
  return s;
}

void BM_Radiance(benchmark::State& state) {
  const Setup& s = GetSetup(static_cast<int>(state.range(0)));
  TraceStats stats;
  uint64_t sample = 0;
  for (auto _ : state) {
    for (size_t i = 0; i < s.rays.size(); ++i) {
      Rng rng(7, i, sample);
      benchmark::DoNotOptimize(s.tracer->Radiance(s.rays[i], rng, &stats));
    }
    ++sample;
  }
  state.counters["rays_per_second"] = benchmark::Counter(double(stats.rays), benchmark::Counter::kIsRate);
  state.counters["rays_per_camera_ray"] = double(stats.rays) / double(s.rays.size() * sample);
  state.SetItemsProcessed(static_cast<int64_t>(s.rays.size() * sample));
  state.SetLabel(kScenes[state.range(0)]);
}

void BM_Intersect(benchmark::State& state) {
  const Setup& s = GetSetup(static_cast<int>(state.range(0)));
  TraceStats stats;
  uint64_t passes = 0;
  for (auto _ : state) {
    for (const Ray& ray : s.rays) {
      Hit hit;
      benchmark::DoNotOptimize(s.tracer->Intersect(ray, 1e9, &hit, &stats));
    }
    ++passes;
  }
  state.counters["rays_per_second"] = benchmark::Counter(double(stats.rays), benchmark::Counter::kIsRate);
  state.SetItemsProcessed(static_cast<int64_t>(s.rays.size() * passes));
  state.SetLabel(kScenes[state.range(0)]);
}

void BM_LampTruth(benchmark::State& state) {
  const Scene& lamp = GetSetup(1).scene;
  const int n = static_cast<int>(state.range(0));
  TruthOptions options;
  options.threads = 2;
  options.target_relative_noise = 0;  // the first batch only: 16 samples per cell
  TruthSummary summary;
  uint64_t rays = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(TrueLightField(lamp, lamp.FindPatch("opening"), MakeGridShape(n, n, n, n), options, {},
                                            &summary));
    rays += summary.rays;
  }
  state.counters["rays_per_second"] = benchmark::Counter(double(rays), benchmark::Counter::kIsRate);
  state.SetLabel("lamp " + std::to_string(n) + "^4");
}

BENCHMARK(BM_Radiance)->DenseRange(0, 2)->ArgName("scene");
BENCHMARK(BM_LampTruth)->Arg(8)->Arg(16)->ArgName("n")->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK(BM_Intersect)->DenseRange(0, 2)->ArgName("scene");

}  // namespace
}  // namespace nfp::acquisition
