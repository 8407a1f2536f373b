// The held-out check (held_out.h).
#include "pipeline/held_out.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <unordered_map>
#include <utility>

#include "nfp/core/file_io.h"
#include "nfp/core/format.h"
#include "nfp/pipeline/error_budget.h"
#include "nfp/render/render.h"
#include "nfp/resample/photometry.h"

namespace nfp::pipeline::internal {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A cell's mean in the held-out check needs this many pixels: with fewer, its
// noise (read noise over a few pixels) would dominate the cell-level residual.
constexpr int64_t kMinHeldOutCellPixels = 4;

// The cell of grid g that q in [0, 1]^4 falls in (1.0 in the last one).
std::array<int, 4> CellAt(const GridShape& g, const std::array<double, 4>& q) {
  std::array<int, 4> cell{};
  for (int a = 0; a < 4; ++a) cell[a] = std::min(g.size[a] - 1, static_cast<int>(q[a] * g.size[a]));
  return cell;
}

class HeldOutCheck {
 public:
  HeldOutCheck(const HeldOutInputs& in)
      : manifest_(in.manifest), calibration_(in.calibration), patches_(in.patches), config_(in.config),
        resample_(in.resample), log_(in.log), progress_(in.progress) {}

  // Per cell a held-out view sees: pixel count and sums of observed,
  // predicted and variance (means over channels).
  struct CellSums {
    int64_t pixels = 0;
    double observed = 0, predicted = 0, variance = 0;
  };
  struct ViewComparison {
    render::View view, seen;  // predicted; observed where compared (0 elsewhere)
    double d2 = 0, o2 = 0, var = 0;
    int64_t pixels = 0;
    std::vector<std::unordered_map<int64_t, CellSums>> cells;  // per patch
  };
  // Renders position i's view from `fields` (one dense field per patch) and
  // compares it with its radiance image wherever a patch is seen in a cell
  // `coverage` marks covered (the held-out fields', for the kept view too, so
  // that the same cells count).
  ViewComparison CompareView(const std::vector<const LightField*>& fields,
                             const std::vector<const std::vector<uint8_t>*>& coverage, int i,
                             const resample::RadianceImage& observed) const {
    std::vector<render::PatchField> pf;
    for (size_t k = 0; k < patches_.size(); ++k) pf.push_back(render::PatchField{&patches_[k].patch, nullptr, fields[k]});
    render::RenderOptions ro;
    ro.threads = config_.threads;
    const acquisition::Pose& pose = calibration_.positions[i].camera_from_luminaire;
    ViewComparison r;
    r.view = render::RenderView(pf, calibration_.camera, pose, ro);
    const render::View& view = r.view;
    const Eigen::Vector3d centre = pose.Inverse().translation;
    r.cells.resize(patches_.size());
    r.seen = view;
    for (float& x : r.seen.radiance.data) x = 0;
    for (int y = 0; y < view.height(); ++y) {
      for (int x = 0; x < view.width(); ++x) {
        if (view.coverage[size_t(y) * view.width() + x] < 1.0f) continue;
        // The nearest patch front this pixel sees, and whether its cell is covered.
        const Eigen::Vector3d ray = pose.rotation.transpose() * calibration_.camera.Unproject({double(x), double(y)});
        double best = INFINITY;
        bool covered = false;
        size_t seen_patch = 0;
        int64_t seen_cell = 0;
        for (size_t k = 0; k < patches_.size(); ++k) {
          const render::PatchHit hit = render::IntersectPatch(patches_[k].patch, centre, ray);
          if (!hit.front || hit.distance_m >= best) continue;
          best = hit.distance_m;
          const GridShape& g = patches_[k].resampled.radiance.shape();
          const std::array<int, 4> cell = CellAt(g, hit.q);
          seen_patch = k;
          seen_cell = g.Index(cell[0], cell[1], cell[2], cell[3]);
          covered = (*coverage[k])[static_cast<size_t>(seen_cell)] != 0;
        }
        bool valid = covered;
        for (int c = 0; c < observed.channels && valid; ++c) valid = observed.Valid(c, x, y);
        if (!valid) continue;
        CellSums& sums = r.cells[seen_patch][seen_cell];
        ++sums.pixels;
        for (int c = 0; c < observed.channels; ++c) {
          const double o = observed.radiance[observed.Offset(c, x, y)];
          const double d = view.radiance.at(x, y, c) - o;
          r.d2 += d * d;
          r.o2 += o * o;
          r.var += observed.variance[observed.Offset(c, x, y)];
          const double per_channel = 1.0 / observed.channels;  // the cell sums hold the mean over channels
          sums.observed += o * per_channel;
          sums.predicted += view.radiance.at(x, y, c) * per_channel;
          sums.variance += observed.variance[observed.Offset(c, x, y)] * per_channel * per_channel;
          r.seen.radiance.data[(size_t(y) * view.width() + x) * view.channels() + c] = static_cast<float>(o);
        }
        ++r.pixels;
      }
    }
    return r;
  }

  // Per patch, the cells position i's view reads: those its pixels' rays
  // meet, and their neighbours on every axis (a quadrilinear lookup blends
  // the cells around its point). The held-out resampling computes these
  // alone (ResampleOptions::cell_mask), a few percent of the grid. One pass
  // over the pixels serves every patch.
  std::vector<std::vector<uint8_t>> CellsSeen(int i) const {
    std::vector<std::vector<uint8_t>> masks;
    for (const HeldOutPatch& p : patches_) masks.emplace_back(static_cast<size_t>(p.resampled.radiance.shape().samples()), 0);
    const acquisition::Pose& pose = calibration_.positions[i].camera_from_luminaire;
    const Eigen::Vector3d centre = pose.Inverse().translation;
    const acquisition::CameraIntrinsics& camera = calibration_.camera;
    for (int y = 0; y < camera.height_px; ++y) {
      for (int x = 0; x < camera.width_px; ++x) {
        const Eigen::Vector3d ray = pose.rotation.transpose() * camera.Unproject({double(x), double(y)});
        for (size_t k = 0; k < patches_.size(); ++k) {
          const render::PatchHit hit = render::IntersectPatch(patches_[k].patch, centre, ray);
          if (!hit.front) continue;
          const GridShape& g = patches_[k].resampled.radiance.shape();
          const std::array<int, 4> c = CellAt(g, hit.q);
          std::array<int, 4> lo{}, hi{};
          for (int a = 0; a < 4; ++a) {
            lo[a] = std::max(0, c[a] - 1);
            hi[a] = std::min(g.size[a] - 1, c[a] + 1);
          }
          for (int l = lo[3]; l <= hi[3]; ++l)
            for (int kk = lo[2]; kk <= hi[2]; ++kk)
              for (int v = lo[1]; v <= hi[1]; ++v)
                for (int u = lo[0]; u <= hi[0]; ++u) masks[k][static_cast<size_t>(g.Index(u, v, kk, l))] = 1;
        }
      }
    }
    return masks;
  }

  // The direction from the patch's centre to a position's camera.
  Eigen::Vector3d CameraDirection(const Patch& patch, int position) const {
    return (calibration_.positions[position].camera_from_luminaire.Inverse().translation - patch.PointAt(0.5, 0.5)).normalized();
  }

  // The angle (rad) from the patch's centre between `centre` and the nearest
  // used camera other than position `except`.
  double NearestCameraAngle(const Patch& patch, const Eigen::Vector3d& centre, const std::vector<int>& used,
                            int except) const {
    const Eigen::Vector3d d = (centre - patch.PointAt(0.5, 0.5)).normalized();
    double best = M_PI;
    for (int u : used) {
      if (u != except) best = std::min(best, std::acos(std::clamp(d.dot(CameraDirection(patch, u)), -1.0, 1.0)));
    }
    return best;
  }

  // The mean over the covered direction cells of (delta / held_angle)^2,
  // delta the angle from the cell's centre direction to the nearest used
  // camera, weighted by the cell's light (its sum of squares over (u, v), as
  // the relative RMS weighs cells): the held-out error's squared scale to
  // the grid's, for an error growing in proportion to the distance.
  double SpacingFactor2(const HeldOutPatch& p, const std::vector<int>& used, double held_angle) const {
    const GridShape& g4 = p.resampled.radiance.shape();
    const std::vector<float>& x = p.resampled.radiance.data();
    const int64_t cells = g4.samples();
    double sum = 0, weight = 0;
    for (int l = 0; l < g4.nl(); ++l) {
      for (int k = 0; k < g4.nk(); ++k) {
        double w = 0;
        bool covered = false;
        for (int v = 0; v < g4.nv(); ++v) {
          for (int u = 0; u < g4.nu(); ++u) {
            const int64_t i = g4.Index(u, v, k, l);
            covered = covered || p.resampled.coverage[size_t(i)] != 0;
            for (int c = 0; c < p.resampled.radiance.channels(); ++c) {
              const double y = x[size_t(c * cells + i)];
              w += y * y;
            }
          }
        }
        if (!covered || !(w > 0)) continue;
        const Eigen::Vector3d d = DirectionAt(p.patch, (k + 0.5) / g4.nk(), (l + 0.5) / g4.nl());
        double best = M_PI;
        for (int u : used) best = std::min(best, std::acos(std::clamp(d.dot(CameraDirection(p.patch, u)), -1.0, 1.0)));
        sum += w * (best / held_angle) * (best / held_angle);
        weight += w;
      }
    }
    return weight > 0 ? sum / weight : 1.0;
  }

  // Cell level sums of one patch in a view: pixel-weighted squared residual
  // of the cell means, their noise variance and the squared observed means,
  // over cells seen by at least kMinHeldOutCellPixels pixels.
  struct PatchCells {
    double d2 = 0, var = 0, o2 = 0;
    int64_t cells = 0;
  };
  static PatchCells SumCells(const std::unordered_map<int64_t, CellSums>& cells) {
    PatchCells s;
    for (const auto& [cell, c] : cells) {
      if (c.pixels < kMinHeldOutCellPixels) continue;
      const double w = static_cast<double>(c.pixels);
      const double o = c.observed / w, d = c.predicted / w - o;
      s.d2 += w * d * d;
      s.o2 += w * o * o;
      s.var += c.variance / w;  // w times the variance of the cell's mean
      ++s.cells;
    }
    return s;
  }

  // Leave-one-position-out (issue 6, item 3, without truth): for a few used
  // positions spread over the gantry, resample without that position (only
  // the cells its view reads), render its view from that field with its
  // calibrated camera (nfp::render), and compare with its own radiance image,
  // pixel by pixel where a patch is seen in a covered cell. Compression is
  // left out: it is the budget's own, exact term (equation 5), and a field
  // of a few percent of the cells would not compress as the whole does. The observed image has its
  // own noise, reported beside the difference (noise_relative_rms); the part
  // above it (excess) is the light field's error in that view.
  json Run(const fs::path& work) {
    json positions = json::array();
    std::vector<int> used, facing;
    for (size_t i = 0; i < calibration_.positions.size(); ++i) {
      if (!calibration_.positions[i].used) continue;
      used.push_back(static_cast<int>(i));
      // Only a camera in front of some patch can see it: a whole-sphere rig's
      // other half would hold out views with nothing to compare.
      const Eigen::Vector3d c = calibration_.positions[i].camera_from_luminaire.Inverse().translation;
      for (const HeldOutPatch& p : patches_) {
        if ((c - p.patch.PointAt(0.5, 0.5)).dot(p.patch.normal) > 0) {
          facing.push_back(static_cast<int>(i));
          break;
        }
      }
    }
    const int count = std::min<int>(config_.held_out_positions, static_cast<int>(facing.size()) - 3);
    if (count <= 0) {
      return {{"positions", positions}, {"mean_relative_rms", nullptr}, {"patches", json::object()},
              {"status", config_.held_out_positions ? "too_few_positions" : "not_asked_for"},
              {"note", config_.held_out_positions ? "too few positions to hold one out" : "not asked for"}};
    }
    resample::ResampleOptions options = config_.MakeResampleOptions();
    options.calibration_draws = 0;  // the check is on the radiance, not its spread
    const resample::Photometry photometry(manifest_, calibration_.camera);
    double sum_rel = 0;
    // Per patch, pooled over the held-out positions: pixel-weighted sums of
    // the cell-level squared residual, of the cell means' noise variance and
    // of the squared observed cell means, for the predicted budget's sampling
    // part: the ratio of the pooled sums, so that a camera that sees mostly
    // dark cells weighs by its light rather than blowing up its own ratio.
    const size_t np = patches_.size();
    std::vector<double> pooled_d2(np, 0.0), pooled_var(np, 0.0), pooled_o2(np, 0.0);
    std::vector<int> sampling_count(np, 0);
    std::vector<double> kept_excess(np, 0.0);       // pooled d2 - var with the position kept
    std::vector<double> held_out_angle2(np, 0.0);   // squared angle to the nearest other camera

    double marked_fraction_sum = 0;  // of the grids' cells resampled, over the held-out positions
    // Resamples every patch without position i, the cells its view reads alone.
    auto fields_without = [&](int i) {
      calibration::Calibration without = calibration_;
      without.positions[i].used = false;
      without.positions[i].reason = "held out";
      std::vector<LightField> fields;
      std::vector<std::vector<uint8_t>> coverage;
      int64_t marked = 0, cells = 0;
      std::vector<std::vector<uint8_t>> masks = CellsSeen(i);
      for (size_t k = 0; k < np; ++k) {
        const HeldOutPatch& p = patches_[k];
        resample::ResampleOptions o = options;
        o.cell_mask = std::move(masks[k]);
        marked += std::count(o.cell_mask.begin(), o.cell_mask.end(), uint8_t{1});
        cells += static_cast<int64_t>(o.cell_mask.size());
        resample::ResampledLightField r = resample_(
            manifest_, without, p.patch, o, [this, i](const std::string& stage, int64_t done, int64_t total) {
              Progress("held out " + std::to_string(i) + ": " + stage, done, total);
            });
        fields.push_back(std::move(r.radiance));
        coverage.push_back(std::move(r.coverage));
      }
      marked_fraction_sum += cells > 0 ? static_cast<double>(marked) / static_cast<double>(cells) : 0.0;
      return std::make_pair(std::move(fields), std::move(coverage));
    };
    for (int j = 0; j < count; ++j) {
      const int i = facing[static_cast<size_t>((j + 0.5) * static_cast<double>(facing.size()) / count)];
      const auto [fields, coverage] = fields_without(i);
      std::vector<const LightField*> field_ptrs, kept_ptrs;
      std::vector<const std::vector<uint8_t>*> coverage_ptrs;
      for (size_t k = 0; k < np; ++k) {
        field_ptrs.push_back(&fields[k]);
        kept_ptrs.push_back(&patches_[k].resampled.radiance);
        coverage_ptrs.push_back(&coverage[k]);
      }
      const resample::RadianceImage observed = photometry.ReadPosition(manifest_.positions[i]);
      const ViewComparison cmp_view = CompareView(field_ptrs, coverage_ptrs, i, observed);
      const render::View& view = cmp_view.view;
      const render::View& seen = cmp_view.seen;
      const double d2 = cmp_view.d2, o2 = cmp_view.o2, var = cmp_view.var;
      const int64_t pixels = cmp_view.pixels;
      const auto& cells = cmp_view.cells;
      // The same view predicted with the position kept: the residual left where
      // a camera looks is the detail within a cell that one pixel's direction
      // sees and a cell's box average (the truth's too) does not hold.
      const acquisition::Pose& pose_i = calibration_.positions[i].camera_from_luminaire;
      const ViewComparison kept = CompareView(kept_ptrs, coverage_ptrs, i, observed);
      const double n = std::max<double>(1, double(pixels) * observed.channels);
      const double obs_rms = std::sqrt(o2 / n);
      const double rel = obs_rms > 0 ? std::sqrt(d2 / n) / obs_rms : 0;
      const double noise = obs_rms > 0 ? std::sqrt(var / n) / obs_rms : 0;
      // Cell level: each cell's mean observed radiance against its mean
      // prediction, weighted by the pixels that saw it; cells seen by fewer
      // than kMinHeldOutCellPixels pixels are too noisy to count.
      json per_patch = json::object();
      for (size_t k = 0; k < np; ++k) {
        const PatchCells s = SumCells(cells[k]);
        const double cd2 = s.d2, cvar = s.var, co2 = s.o2;
        const int64_t used_cells = s.cells;
        if (used_cells == 0 || !(co2 > 0)) continue;
        const double cell_rel = std::sqrt(cd2 / co2), cell_noise = std::sqrt(cvar / co2);
        json& pj = per_patch[patches_[k].patch.name];
        pj = {{"cells", used_cells}, {"cell_relative_rms", cell_rel}, {"cell_noise_relative_rms", cell_noise},
              {"cell_excess_relative_rms", std::sqrt(std::max(0.0, cell_rel * cell_rel - cell_noise * cell_noise))}};
        const PatchCells sk = SumCells(kept.cells[k]);
        pj["kept_cell_excess_relative_rms"] = std::sqrt(std::max(0.0, (sk.d2 - sk.var) / co2));
        pooled_d2[k] += cd2;
        pooled_var[k] += cvar;
        pooled_o2[k] += co2;
        kept_excess[k] += sk.d2 - sk.var;
        const double angle = NearestCameraAngle(patches_[k].patch, pose_i.Inverse().translation, used, i);
        held_out_angle2[k] += angle * angle;
        ++sampling_count[k];
        pj["held_out_angle_deg"] = angle * 180 / M_PI;
      }
      positions.push_back({{"position", manifest_.positions[i].index}, {"pixels", pixels}, {"observed_rms", obs_rms},
                           {"relative_rms", rel}, {"noise_relative_rms", noise},
                           {"excess_relative_rms", std::sqrt(std::max(0.0, rel * rel - noise * noise))},
                           {"patches", per_patch}});
      sum_rel += rel;
      log_("  held out position " + std::to_string(manifest_.positions[i].index) + ": its image predicted to " +
           Percent(rel) + " relative RMS over " + std::to_string(pixels) + " px (image noise " + Percent(noise) + ")");
      if (j == 0) {
        const render::Comparison cmp = render::MakeComparison(seen, view);
        const fs::path png = work / "held_out.png";
        fs::create_directories(work);
        render::WritePng8(png, cmp.picture);
        figure_ = Figure{.id = "held_out_view",
                   .title = "Held-out position " + std::to_string(manifest_.positions[i].index) +
                            ": observed | predicted | difference",
                   .caption = "The radiance image of a position left out of resampling, beside its view rendered "
                              "from the light field resampled without it, and |dY| in false colour; compared "
                              "where a patch is seen in a covered cell (black elsewhere in the first panel).",
                   .png = ReadFile(png, 64 << 20)};
      }
    }
    json sampling = json::object();
    for (size_t k = 0; k < np; ++k) {
      const bool known = sampling_count[k] > 0 && pooled_o2[k] > 0;
      const double held2 = known ? std::max(0.0, (pooled_d2[k] - pooled_var[k]) / pooled_o2[k]) : 0.0;
      const double kept2 = known ? std::max(0.0, kept_excess[k] / pooled_o2[k]) : 0.0;
      const double excess1 = std::max(0.0, held2 - kept2);
      const double held_angle = known ? std::sqrt(held_out_angle2[k] / sampling_count[k]) : 0.0;
      // Spacing: the held-out directions lie a whole camera spacing from the
      // nearest camera left, a cell of the grid on average much nearer; with
      // the error growing in proportion to that distance (first order), the
      // grid's error is the held-out one times the light-weighted RMS of
      // (delta_cell / held angle) over the covered direction cells.
      const double factor2 = held_angle > 0 ? SpacingFactor2(patches_[k], used, held_angle) : 1.0;
      const double sampling2 = factor2 * excess1;
      sampling[patches_[k].patch.name] = {
          {"sampling_relative_rms", known ? json(std::sqrt(sampling2)) : json(nullptr)},
          {"positions", sampling_count[k]},
          {"held_out_relative_rms", known ? json(std::sqrt(held2)) : json(nullptr)},
          {"kept_relative_rms", known ? json(std::sqrt(kept2)) : json(nullptr)},
          {"held_out_angle_deg", held_angle * 180 / M_PI},
          {"spacing_ratio", std::sqrt(factor2)}};
    }
    return {{"positions", positions}, {"mean_relative_rms", sum_rel / count}, {"patches", sampling},
            {"status", "measured"}, {"note", "each position resampled out and predicted from the light field resampled without it"},
            {"cells_resampled_fraction", marked_fraction_sum / count}};
  }

  std::optional<Figure> figure_;

 private:
  void Progress(const std::string& label, int64_t done, int64_t total) {
    if (progress_) progress_(label, done, total);
  }

  const acquisition::CaptureManifest& manifest_;
  const calibration::Calibration& calibration_;
  const std::vector<HeldOutPatch>& patches_;
  const PipelineConfig& config_;
  const decltype(StageFunctions::resample)& resample_;
  const std::function<void(const std::string&)>& log_;
  const ProcessProgress& progress_;
};

}  // namespace

HeldOutResult RunHeldOutCheck(const HeldOutInputs& inputs, const fs::path& work) {
  HeldOutCheck check(inputs);
  HeldOutResult r;
  r.report = check.Run(work);
  r.figure = std::move(check.figure_);
  return r;
}

}  // namespace nfp::pipeline::internal
