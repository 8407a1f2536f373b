#include "nfp/acquisition/light_field.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>
#include <vector>

#include "nfp/core/error.h"

namespace nfp::acquisition {
namespace {
constexpr int kMaxSamplesPerAxis = 16;
constexpr int kMaxThreads = 1024;
}  // namespace

void TruthOptions::Validate() const {
  if (samples_per_axis < 1 || samples_per_axis > kMaxSamplesPerAxis) {
    throw Error({.field = "truth.samples_per_axis", .value = std::to_string(samples_per_axis),
                 .rule = "must be in [1, " + std::to_string(kMaxSamplesPerAxis) + "]"});
  }
  if (threads < 0 || threads > kMaxThreads) {
    throw Error({.field = "truth.threads", .value = std::to_string(threads),
                 .rule = "must be in [0, " + std::to_string(kMaxThreads) + "]"});
  }
  tracer.Validate();
}

LightField TrueLightField(const Scene& scene, const Patch& patch, const GridShape& shape,
                          const TruthOptions& options, const ProgressCallback& progress, TruthSummary* summary) {
  options.Validate();
  ValidatePatch(patch);
  ValidateGridShape(shape);
  const auto start = std::chrono::steady_clock::now();
  const Tracer tracer(scene, options.tracer);
  LightField field(shape, 3);
  const int s = options.samples_per_axis;
  const int64_t per_cell = int64_t{s} * s * s * s;
  const double inv_s = 1.0 / s;

  // Work unit: one (k, l) direction cell with all (u, v); directions wholly
  // outside the disk are skipped at once.
  const int64_t units = int64_t{shape.nk()} * shape.nl();
  const int threads = static_cast<int>(std::clamp<int64_t>(
      options.threads > 0 ? options.threads : std::max(1u, std::thread::hardware_concurrency()), 1, units));
  std::atomic<int64_t> next{0};
  std::atomic<int64_t> done{0};
  std::atomic<uint64_t> rays{0}, samples{0};
  std::mutex progress_mutex;
  const int64_t n = shape.samples();

  auto worker = [&]() {
    TraceStats stats;
    uint64_t inside = 0;
    for (int64_t unit; (unit = next.fetch_add(1)) < units;) {
      const int k = static_cast<int>(unit % shape.nk());
      const int l = static_cast<int>(unit / shape.nk());
      const double k0 = double(k) / shape.nk(), k1 = double(k + 1) / shape.nk();
      const double l0 = double(l) / shape.nl(), l1 = double(l + 1) / shape.nl();
      // Nearest point of the cell to the disk centre (0.5, 0.5): if outside, skip.
      const double kc = std::clamp(0.5, k0, k1), lc = std::clamp(0.5, l0, l1);
      const bool touches_disk = MuFromKappa(kc) * MuFromKappa(kc) + MuFromKappa(lc) * MuFromKappa(lc) < 1.0;
      for (int v = 0; touches_disk && v < shape.nv(); ++v) {
        for (int u = 0; u < shape.nu(); ++u) {
          const int64_t cell = shape.Index(u, v, k, l);
          Eigen::Vector3d sum = Eigen::Vector3d::Zero();
          for (int64_t j = 0; j < per_cell; ++j) {
            Rng rng(options.seed, static_cast<uint64_t>(cell), static_cast<uint64_t>(j));
            const int64_t ja = j % s, jb = (j / s) % s, jc = (j / (s * s)) % s, jd = j / (s * s * s);
            const double kappa = (k + (double(jc) + rng.Uniform()) * inv_s) / shape.nk();
            const double lambda = (l + (double(jd) + rng.Uniform()) * inv_s) / shape.nl();
            const double mx = MuFromKappa(kappa), my = MuFromKappa(lambda);
            if (mx * mx + my * my >= 1.0) continue;  // outside the direction disk: L = 0
            const double uu = (u + (double(ja) + rng.Uniform()) * inv_s) / shape.nu();
            const double vv = (v + (double(jb) + rng.Uniform()) * inv_s) / shape.nv();
            const Eigen::Vector3d d = DirectionAt(patch, kappa, lambda);
            sum += tracer.Radiance({patch.PointAt(uu, vv), -d}, rng, &stats);
            ++inside;
          }
          sum /= static_cast<double>(per_cell);
          for (int c = 0; c < 3; ++c) field.data()[static_cast<size_t>(c * n + cell)] = static_cast<float>(sum[c]);
        }
      }
      const int64_t finished = done.fetch_add(1) + 1;
      if (progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress(static_cast<double>(finished) / static_cast<double>(units));
      }
    }
    rays += stats.rays;
    samples += inside;
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();

  field.CheckFinite("true light field");
  if (summary) {
    summary->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    summary->rays = rays.load();
    summary->samples = samples.load();
    summary->rays_per_second = summary->seconds > 0 ? double(summary->rays) / summary->seconds : 0.0;
    summary->threads = threads;
    summary->used_bvh = tracer.uses_bvh();
    summary->used_nee = tracer.uses_nee();
    summary->max_bounces = tracer.max_bounces();
  }
  return field;
}

}  // namespace nfp::acquisition
