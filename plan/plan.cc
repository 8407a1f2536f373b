// Adaptive positions (plan.h has the method).
#include "nfp/plan/plan.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "nfp/core/error.h"

namespace nfp::plan {
namespace {

// Linear interpolation's error ~ h^2 L'': its square ~ h^4.
constexpr double kGapExponent = 4.0;

// Direction cosines (mu_x, mu_y) on the patch: the Nusselt disk the grid's
// direction cells tile, where the cells are equal and the error is counted.
Eigen::Vector2d Mu(const Patch& patch, const Eigen::Vector3d& d) { return {d.dot(patch.tangent), d.dot(patch.bitangent())}; }

// The luminance of a cell (Y of RGB, or the one channel).
double Luminance(const LightField& f, int u, int v, int k, int l) {
  if (f.channels() == 1) return f.at(u, v, k, l);
  return nfp::Luminance(f.at(u, v, k, l, 0), f.at(u, v, k, l, 1), f.at(u, v, k, l, 2));
}

// Per direction cell (k, l), the discrete Laplacian's energy over the
// spatial cells, averaged over its 3x3 direction neighbourhood; cells no
// camera covers take the mean of the covered ones (detail unknown, not none).
std::vector<double> AngularDetail(const resample::ResampledLightField& r) {
  const LightField& f = r.radiance;
  const GridShape& g = f.shape();
  const int nk = g.nk(), nl = g.nl();
  std::vector<double> detail(static_cast<size_t>(nk * nl), 0.0);
  std::vector<char> known(detail.size(), 0);
  auto covered = [&](int u, int v, int k, int l) { return r.coverage[static_cast<size_t>(g.Index(u, v, k, l))] != 0; };
  for (int l = 0; l < nl; ++l) {
    for (int k = 0; k < nk; ++k) {
      double sum = 0;
      int64_t n = 0;
      for (int v = 0; v < g.nv(); ++v) {
        for (int u = 0; u < g.nu(); ++u) {
          if (!covered(u, v, k, l)) continue;
          double mean = 0;
          int m = 0;
          for (const auto& [dk, dl] : {std::pair{-1, 0}, std::pair{1, 0}, std::pair{0, -1}, std::pair{0, 1}}) {
            const int kk = k + dk, ll = l + dl;
            if (kk < 0 || kk >= nk || ll < 0 || ll >= nl || !covered(u, v, kk, ll)) continue;
            mean += Luminance(f, u, v, kk, ll);
            ++m;
          }
          if (m == 0) continue;
          const double d = Luminance(f, u, v, k, l) - mean / m;
          sum += d * d;
          ++n;
        }
      }
      if (n > 0) {
        detail[static_cast<size_t>(l * nk + k)] = sum / static_cast<double>(n);
        known[static_cast<size_t>(l * nk + k)] = 1;
      }
    }
  }
  double known_sum = 0;
  int known_n = 0;
  for (size_t i = 0; i < detail.size(); ++i) {
    if (known[i]) known_sum += detail[i], ++known_n;
  }
  const double fill = known_n > 0 ? known_sum / known_n : 0.0;
  for (size_t i = 0; i < detail.size(); ++i) {
    if (!known[i]) detail[i] = fill;
  }
  std::vector<double> smooth(detail.size(), 0.0);
  for (int l = 0; l < nl; ++l) {
    for (int k = 0; k < nk; ++k) {
      double s = 0;
      int m = 0;
      for (int ll = std::max(0, l - 1); ll <= std::min(nl - 1, l + 1); ++ll) {
        for (int kk = std::max(0, k - 1); kk <= std::min(nk - 1, k + 1); ++kk) s += detail[static_cast<size_t>(ll * nk + kk)], ++m;
      }
      smooth[static_cast<size_t>(l * nk + k)] = s / m;
    }
  }
  return smooth;
}

acquisition::Hemisphere HemisphereOf(const acquisition::CaptureManifest& capture) {
  bool below = false, above = false;
  for (const acquisition::CapturePosition& p : capture.positions) {
    below = below || p.nominal_angles.latitude_deg < 0;
    above = above || p.nominal_angles.latitude_deg > 0;
  }
  if (below && above) return acquisition::Hemisphere::kFull;
  return above ? acquisition::Hemisphere::kUpper : acquisition::Hemisphere::kLower;
}

}  // namespace

void PlanOptions::Validate() const {
  if (add < 1 || add > acquisition::kMaxListedPositions) {
    throw Error({.field = "add", .value = std::to_string(add), .rule = "must be 1 to 100000 positions"});
  }
  if (candidates < 0 || candidates > 1000000) {
    throw Error({.field = "candidates", .value = std::to_string(candidates), .rule = "must be 0 (automatic) to 1000000"});
  }
  ValidateGridShape(grid, "grid");
}

acquisition::PositionList PlanPositions(const acquisition::CaptureManifest& capture,
                                        const calibration::Calibration& calibration, const Patch& patch,
                                        const PlanOptions& options, PlanSummary* summary) {
  options.Validate();
  const auto start = std::chrono::steady_clock::now();
  const Eigen::Vector3d centre = patch.PointAt(0.5, 0.5);
  acquisition::PositionList out;
  int kept = 0;
  std::vector<Eigen::Vector2d> cameras;  // Nusselt coordinates of the directions from the patch centre
  NFP_CHECK_EQ(calibration.positions.size(), capture.positions.size());
  for (size_t i = 0; i < capture.positions.size(); ++i) {
    if (!calibration.positions[i].used) continue;
    out.positions.push_back({.angles = capture.positions[i].nominal_angles});
    ++kept;
    const Eigen::Vector3d d = (calibration.positions[i].camera_from_luminaire.Inverse().translation - centre).normalized();
    if (d.dot(patch.normal) > 0) cameras.push_back(Mu(patch, d));  // a camera behind the patch samples none of it
  }
  if (cameras.size() < 3) {
    throw Error({.field = "positions", .value = std::to_string(cameras.size()) + " used",
                 .rule = "a plan needs a first pass with at least three calibrated positions"});
  }

  resample::ResampleOptions ro;
  ro.method = options.method;
  ro.grid = options.grid;
  ro.threads = options.threads;
  const resample::ResampledLightField first = resample::Resample(capture, calibration, patch, ro);
  const std::vector<double> detail = AngularDetail(first);
  const int nk = options.grid.nk(), nl = options.grid.nl();

  // Candidates: gantry positions the capture's gantry can take, seen from
  // the patch's front side, with the detail of the direction cell they see.
  const int count = options.candidates > 0 ? options.candidates
                                           : std::max(512, 16 * static_cast<int>(capture.positions.size()));
  struct Candidate {
    acquisition::GantryAngles angles;
    Eigen::Vector2d mu;
    double detail = 0;
    double nearest = 2;  // distance in mu to the nearest camera so far (the disk's diameter at most)
  };
  // The first pass's reach: candidates more grazing than its most grazing
  // camera would extend coverage, which this measure cannot score (on the
  // lamp, 80 such positions added to 80 raised the error: docs/plan.md).
  double reach = 0;
  for (const Eigen::Vector2d& cam : cameras) reach = std::max(reach, cam.norm());
  if (options.extend_reach) reach = 1.0;
  std::vector<Candidate> candidates;
  for (const acquisition::GantryAngles& a : acquisition::EqualAreaPositions(HemisphereOf(capture), count)) {
    const Eigen::Vector3d d = (acquisition::NominalCameraFromLuminaire(capture.gantry, a).Inverse().translation - centre).normalized();
    if (d.dot(patch.normal) <= 0) continue;
    const Eigen::Vector2d mu = Mu(patch, d);
    if (mu.norm() > reach) continue;
    const int k = std::clamp(static_cast<int>((mu.x() + 1) / 2 * nk), 0, nk - 1);
    const int l = std::clamp(static_cast<int>((mu.y() + 1) / 2 * nl), 0, nl - 1);
    Candidate c{.angles = a, .mu = mu, .detail = detail[static_cast<size_t>(l * nk + k)]};
    for (const Eigen::Vector2d& cam : cameras) c.nearest = std::min(c.nearest, (mu - cam).norm());
    candidates.push_back(c);
  }
  if (candidates.empty()) throw Error({.field = "candidates", .rule = "no gantry position sees the patch's front"});
  const bool weigh = options.weigh_by_detail;
  auto score = [weigh](const Candidate& c) { return (weigh ? c.detail : 1.0) * std::pow(c.nearest, kGapExponent); };
  double before = 0;
  for (const Candidate& c : candidates) before += score(c);

  for (int added = 0; added < options.add; ++added) {
    const auto best = std::max_element(candidates.begin(), candidates.end(),
                                       [&](const Candidate& a, const Candidate& b) { return score(a) < score(b); });
    const double s = score(*best);
    if (!(s > 0)) break;  // nothing left the measure can see
    out.positions.push_back({.angles = best->angles, .planned = true, .score = before > 0 ? s / before : 0.0});
    const Eigen::Vector2d mu = best->mu;
    for (Candidate& c : candidates) c.nearest = std::min(c.nearest, (c.mu - mu).norm());
  }
  double after = 0;
  for (const Candidate& c : candidates) after += score(c);

  out.source = "nfp plan: " + std::to_string(kept) + " kept, " +
               std::to_string(static_cast<int>(out.positions.size()) - kept) + " planned on " + patch.name + " from " +
               capture.directory.string();
  if (summary) {
    summary->kept = kept;
    summary->added = static_cast<int>(out.positions.size()) - kept;
    summary->candidates = static_cast<int>(candidates.size());
    summary->predicted_remaining = before > 0 ? after / before : 1.0;
    summary->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return out;
}

}  // namespace nfp::plan
