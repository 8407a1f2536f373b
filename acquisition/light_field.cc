#include "nfp/acquisition/light_field.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <mutex>
#include <thread>
#include <vector>

#include "nfp/acquisition/sobol.h"
#include "nfp/core/error.h"

namespace nfp::acquisition {
namespace {
constexpr int kMaxSamples = 65536;
constexpr int kMaxThreads = 1024;
// Rng index for a half's scramble seed: above any sample index, so it never
// shares a stream with the tracer's per-sample generators.
constexpr uint64_t kScrambleIndex = uint64_t{1} << 40;

bool PowerOfTwo(int n) { return n > 0 && std::has_single_bit(static_cast<unsigned>(n)); }

// The first-batch statistics of one cell: its samples' variance (mean over
// channels) about the first sample, so identical samples give exactly 0.
struct SampleSpread {
  Eigen::Vector3d first = Eigen::Vector3d::Zero(), s1 = Eigen::Vector3d::Zero(), s2 = Eigen::Vector3d::Zero();
  int n = 0;
  void Add(const Eigen::Vector3d& x) {
    if (n == 0) first = x;
    const Eigen::Vector3d d = x - first;
    s1 += d;
    s2 += d.cwiseProduct(d);
    ++n;
  }
  double Variance() const {
    if (n < 2) return 0.0;
    const Eigen::Vector3d var = (s2 - s1.cwiseProduct(s1) / n) / (n - 1);
    return std::max(0.0, var.mean());
  }
};
}  // namespace

void TruthOptions::Validate() const {
  auto bad = [](const char* field, double value, const std::string& rule) {
    throw Error({.field = field, .value = std::to_string(value), .rule = rule});
  };
  if (!PowerOfTwo(first_samples) || first_samples < 2 || first_samples > kMaxSamples) {
    bad("truth.first_samples", first_samples, "must be a power of two in [2, " + std::to_string(kMaxSamples) + "]");
  }
  if (!PowerOfTwo(max_samples) || max_samples < first_samples || max_samples > kMaxSamples) {
    bad("truth.max_samples", max_samples,
        "must be a power of two in [first_samples, " + std::to_string(kMaxSamples) + "]");
  }
  if (!(target_relative_noise >= 0.0) || !std::isfinite(target_relative_noise)) {
    bad("truth.target_relative_noise", target_relative_noise, "must be finite and >= 0");
  }
  if (threads < 0 || threads > kMaxThreads) {
    bad("truth.threads", threads, "must be in [0, " + std::to_string(kMaxThreads) + "]");
  }
  tracer.Validate();
}

TruthField TrueLightFieldWithNoise(const Scene& scene, const Patch& patch, const GridShape& shape,
                                   const TruthOptions& options, const ProgressCallback& progress,
                                   TruthSummary* summary) {
  options.Validate();
  ValidatePatch(patch);
  ValidateGridShape(shape);
  const auto start = std::chrono::steady_clock::now();
  const Tracer tracer(scene, options.tracer);
  const int64_t n = shape.samples();
  // While sampling, `a` and `b` hold the means of the two independent
  // estimates; at the end they become the truth and its noise variance.
  TruthField out{LightField(shape, 3), LightField(shape, 3)};
  std::vector<float>& a = out.radiance.data();
  std::vector<float>& b = out.noise_variance.data();
  std::vector<float> sigma(static_cast<size_t>(n), 0.0f);    // per-sample standard deviation, first batch
  std::vector<int32_t> target(static_cast<size_t>(n), 0);   // samples per cell wanted (A and B together)

  // Work unit: one (k, l) direction cell with all (u, v); directions wholly
  // outside the disk are skipped at once.
  const int64_t units = int64_t{shape.nk()} * shape.nl();
  const int threads = static_cast<int>(std::clamp<int64_t>(
      options.threads > 0 ? options.threads : std::max(1u, std::thread::hardware_concurrency()), 1, units));
  std::atomic<uint64_t> rays{0}, samples{0};
  std::mutex progress_mutex;

  // Samples [from, to) of half h of one cell: their radiance summed.
  auto trace_half = [&](int u, int v, int k, int l, int64_t cell, int h, int from, int to, TraceStats* stats,
                        uint64_t* inside, SampleSpread* spread) {
    const uint64_t stream = 2 * static_cast<uint64_t>(cell) + static_cast<uint64_t>(h);
    const uint64_t scramble = Rng(options.seed, stream, kScrambleIndex).NextU64();
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int j = from; j < to; ++j) {
      // Sobol's dimensions 1 and 2 (the best 2D projection) go to the
      // directions, where the tubes' and blades' edges are sharpest; 3 and 4
      // to the point; 5-8 to the first diffuse vertex's light sample and
      // bounce, the shading noise of a diffuse housing.
      const std::array<double, kSobolDimensions> p = ScrambledSobol(static_cast<uint32_t>(j), scramble);
      const VertexUniforms first{{p[4], p[5]}, {p[6], p[7]}};
      const double kappa = (k + p[0]) / shape.nk(), lambda = (l + p[1]) / shape.nl();
      const double mx = MuFromKappa(kappa), my = MuFromKappa(lambda);
      Eigen::Vector3d x = Eigen::Vector3d::Zero();
      if (mx * mx + my * my < 1.0) {  // outside the direction disk: L = 0
        const double uu = (u + p[2]) / shape.nu(), vv = (v + p[3]) / shape.nv();
        Rng rng(options.seed, stream, static_cast<uint64_t>(j));
        x = tracer.Radiance({patch.PointAt(uu, vv), -DirectionAt(patch, kappa, lambda)}, rng, stats, &first);
        ++*inside;
      }
      sum += x;
      if (spread) spread->Add(x);
    }
    return sum;
  };

  // Runs `cell_work(u, v, k, l, cell, stats, inside)` over every cell that
  // touches the disk, on the pool; progress maps this pass onto [p0, p1].
  auto for_each_cell = [&](double p0, double p1, const auto& cell_work) {
    std::atomic<int64_t> next{0}, done{0};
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
          for (int u = 0; u < shape.nu(); ++u) cell_work(u, v, k, l, shape.Index(u, v, k, l), &stats, &inside);
        }
        const int64_t finished = done.fetch_add(1) + 1;
        if (progress) {
          std::lock_guard<std::mutex> lock(progress_mutex);
          progress(p0 + (p1 - p0) * static_cast<double>(finished) / static_cast<double>(units));
        }
      }
      rays += stats.rays;
      samples += inside;
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
    worker();
    for (std::thread& t : pool) t.join();
  };

  // Pass 1: the first batch everywhere.
  const int half0 = options.first_samples / 2;
  const bool refine = options.target_relative_noise > 0 && options.max_samples > options.first_samples;
  for_each_cell(0.0, refine ? 0.25 : 1.0, [&](int u, int v, int k, int l, int64_t cell, TraceStats* stats,
                                             uint64_t* inside) {
    SampleSpread spread;
    const Eigen::Vector3d sa = trace_half(u, v, k, l, cell, 0, 0, half0, stats, inside, &spread);
    const Eigen::Vector3d sb = trace_half(u, v, k, l, cell, 1, 0, half0, stats, inside, &spread);
    for (int c = 0; c < 3; ++c) {
      a[static_cast<size_t>(c * n + cell)] = static_cast<float>(sa[c] / half0);
      b[static_cast<size_t>(c * n + cell)] = static_cast<float>(sb[c] / half0);
    }
    sigma[static_cast<size_t>(cell)] = static_cast<float>(std::sqrt(spread.Variance()));
  });

  // Allocation: n_i = 3 sigma_i S / V minimises the samples for a Monte
  // Carlo variance sum_i 3 sigma_i^2 / n_i = V (summed over the 3 channels),
  // with S = sum_j sigma_j and V the target's share: t^2 times the field's
  // mean square times the number of values.
  int64_t refined = 0, at_max = 0;
  if (refine) {
    double sum_sq = 0.0, sum_sigma = 0.0;
    for (size_t i = 0; i < a.size(); ++i) sum_sq += 0.25 * (double(a[i]) + b[i]) * (double(a[i]) + b[i]);
    for (float s : sigma) sum_sigma += s;
    const double budget = options.target_relative_noise * options.target_relative_noise * sum_sq;
    for (int64_t i = 0; i < n; ++i) {
      const double s = sigma[static_cast<size_t>(i)];
      if (s == 0.0 || budget <= 0.0) continue;
      const double wanted = std::ceil(3.0 * s * sum_sigma / budget);
      if (wanted <= options.first_samples) continue;
      const int cap = options.max_samples;
      const int ni = wanted >= cap ? cap : static_cast<int>(std::bit_ceil(static_cast<unsigned>(wanted)));
      target[static_cast<size_t>(i)] = ni;
      ++refined;
      at_max += ni == cap;
    }
    // Pass 2: the rest of each refined cell's Sobol prefix, both halves.
    for_each_cell(0.25, 1.0, [&](int u, int v, int k, int l, int64_t cell, TraceStats* stats, uint64_t* inside) {
      const int ni = target[static_cast<size_t>(cell)];
      if (ni == 0) return;
      const int half = ni / 2;
      for (int h = 0; h < 2; ++h) {
        std::vector<float>& mean = h == 0 ? a : b;
        const Eigen::Vector3d rest = trace_half(u, v, k, l, cell, h, half0, half, stats, inside, nullptr);
        for (int c = 0; c < 3; ++c) {
          float& m = mean[static_cast<size_t>(c * n + cell)];
          m = static_cast<float>((double(m) * half0 + rest[c]) / half);
        }
      }
    });
  }

  // The truth is the mean of A and B; the variance of that mean, (A - B)^2 / 4.
  double noise_sum = 0.0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double ma = a[i], mb = b[i];
    a[i] = static_cast<float>(0.5 * (ma + mb));
    b[i] = static_cast<float>(0.25 * (ma - mb) * (ma - mb));
    noise_sum += b[i];
  }
  out.radiance.CheckFinite("true light field");
  if (summary) {
    summary->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    summary->rays = rays.load();
    summary->samples = samples.load();
    summary->rays_per_second = summary->seconds > 0 ? double(summary->rays) / summary->seconds : 0.0;
    summary->threads = threads;
    summary->used_bvh = tracer.uses_bvh();
    summary->used_nee = tracer.uses_nee();
    summary->max_bounces = tracer.max_bounces();
    summary->field_rms = out.radiance.Rms();
    const double noise_rms = std::sqrt(noise_sum / static_cast<double>(a.size()));
    summary->noise_relative_rms = summary->field_rms > 0 ? noise_rms / summary->field_rms : 0.0;
    summary->cells_refined = refined;
    summary->cells_at_max = at_max;
  }
  return out;
}

LightField TrueLightField(const Scene& scene, const Patch& patch, const GridShape& shape,
                          const TruthOptions& options, const ProgressCallback& progress, TruthSummary* summary) {
  return TrueLightFieldWithNoise(scene, patch, shape, options, progress, summary).radiance;
}

}  // namespace nfp::acquisition
