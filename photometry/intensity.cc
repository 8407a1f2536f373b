#include "nfp/photometry/intensity.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "nfp/codec/photometry.h"
#include "nfp/core/error.h"
#include "nfp/core/grid.h"
#include "nfp/core/patch.h"
#include "angular_lookup.h"
#include "fail.h"

namespace nfp::photometry {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

using internal::Fail;

bool DividesEvenly(double range, double step) {
  const double n = range / step;
  return std::abs(n - std::round(n)) < 1e-6 * std::max(1.0, n);
}

std::vector<double> Steps(double first, double last, double step) {
  const int n = static_cast<int>(std::lround((last - first) / step));
  std::vector<double> out(n + 1);
  for (int i = 0; i <= n; ++i) out[i] = first + (last - first) * i / n;
  return out;
}

// Index i and weight t of `x` between ascending samples: x = (1-t) a[i] + t a[i+1].
void Bracket(const std::vector<double>& a, double x, size_t* i, double* t) {
  if (a.size() == 1 || x <= a.front()) {
    *i = 0;
    *t = 0.0;
    return;
  }
  if (x >= a.back()) {
    *i = a.size() - 2;
    *t = 1.0;
    return;
  }
  const size_t hi = static_cast<size_t>(std::upper_bound(a.begin(), a.end(), x) - a.begin());
  *i = hi - 1;
  *t = (x - a[*i]) / (a[hi] - a[*i]);
}

// C folded into the stored planes of `symmetry`, degrees in [0, 360).
double FoldC(double c, Symmetry symmetry) {
  c = std::fmod(c, 360.0);
  if (c < 0) c += 360.0;
  switch (symmetry) {
    case Symmetry::kNone: return c;
    case Symmetry::kRotational: return 0.0;
    case Symmetry::kBilateral: return c > 180.0 ? 360.0 - c : c;
    case Symmetry::kQuadrilateral: {
      if (c > 180.0) c = 360.0 - c;
      return c > 90.0 ? 180.0 - c : c;
    }
  }
  return c;
}

double RelativeRms(double sum_sq_diff, double sum_sq, size_t n) {
  if (n == 0 || sum_sq <= 0.0) return 0.0;
  return std::sqrt(sum_sq_diff / sum_sq);
}

}  // namespace

const char* SymmetryName(Symmetry symmetry) {
  switch (symmetry) {
    case Symmetry::kNone: return "none";
    case Symmetry::kBilateral: return "bilateral";
    case Symmetry::kQuadrilateral: return "quadrilateral";
    case Symmetry::kRotational: return "rotational";
  }
  return "?";
}

Symmetry ParseSymmetry(const std::string& name, const std::string& field) {
  for (Symmetry s : {Symmetry::kNone, Symmetry::kBilateral, Symmetry::kQuadrilateral, Symmetry::kRotational})
    if (name == SymmetryName(s)) return s;
  Fail("", field, name, "must be none, bilateral, quadrilateral or rotational");
}

void PhotometricFrame::Validate(const std::string& field) const {
  if (!nadir.allFinite() || !c0.allFinite()) Fail("", field, "", "nadir and c0 must be finite");
  if (std::abs(nadir.norm() - 1.0) > 1e-9 || std::abs(c0.norm() - 1.0) > 1e-9)
    Fail("", field, "", "nadir and c0 must be unit vectors");
  if (std::abs(nadir.dot(c0)) > 1e-9) Fail("", field, "", "nadir and c0 must be orthogonal");
}

Eigen::Vector3d PhotometricFrame::Direction(double c_deg, double gamma_deg) const {
  const double c = c_deg * kDeg, g = gamma_deg * kDeg;
  return std::sin(g) * (std::cos(c) * c0 + std::sin(c) * c90()) + std::cos(g) * nadir;
}

void AngleGrid::Validate(const std::string& field) const {
  const std::string value = std::to_string(c_step_deg) + "," + std::to_string(gamma_step_deg);
  if (!std::isfinite(c_step_deg) || !std::isfinite(gamma_step_deg) || c_step_deg < 0.1 || gamma_step_deg < 0.1)
    Fail("", field, value, "both steps must be finite and at least 0.1 degree");
  if (!DividesEvenly(90.0, c_step_deg))
    Fail("", field, value, "the C step must divide 90 degrees into whole steps (e.g. 5, 10, 15, 22.5)");
  if (!DividesEvenly(180.0, gamma_step_deg))
    Fail("", field, value, "the gamma step must divide 180 degrees into whole steps (e.g. 1, 2.5, 5)");
}

double IntensityTable::Interpolate(double c_any, double gamma_any) const {
  const double c = FoldC(c_any, symmetry);
  const double g = std::clamp(gamma_any, 0.0, 180.0);
  // A file that stops at 90 (or starts there) has no light beyond it.
  if (gamma_deg.empty() || g < gamma_deg.front() - 1e-9 || g > gamma_deg.back() + 1e-9) return 0.0;
  size_t gi = 0;
  double gt = 0.0;
  Bracket(gamma_deg, g, &gi, &gt);
  auto plane = [&](size_t ci) {
    if (gamma_deg.size() == 1) return at(ci, 0);
    return (1.0 - gt) * at(ci, gi) + gt * at(ci, gi + 1);
  };
  if (c_deg.size() == 1) return plane(0);
  if (symmetry == Symmetry::kNone && c > c_deg.back()) {  // wraps from the last plane to C = 360
    const double t = (c - c_deg.back()) / (360.0 - c_deg.back());
    return (1.0 - t) * plane(c_deg.size() - 1) + t * plane(0);
  }
  size_t ci = 0;
  double ct = 0.0;
  Bracket(c_deg, c, &ci, &ct);
  return (1.0 - ct) * plane(ci) + ct * plane(ci + 1);
}

double IntensityTable::MaxCandela() const {
  return candela.empty() ? 0.0 : *std::max_element(candela.begin(), candela.end());
}

FarFieldIntensity::FarFieldIntensity(std::span<const codec::CompressedLightField* const> patches,
                                     std::span<const std::string> names) {
  NFP_CHECK_EQ(patches.size(), names.size());
  if (patches.empty()) Fail("", "patches", "0", "a luminaire needs at least one .wlf");
  for (size_t p = 0; p < patches.size(); ++p) {
    const codec::CompressedLightField& field = *patches[p];
    if (field.units() != "cd/m^2")
      Fail(names[p], "units", field.units(),
           "photometric exports need luminance in cd/m^2 (this .wlf has no photometric units)");
    if (field.channels() != 1 && field.channels() != 3)
      Fail(names[p], "channels", std::to_string(field.channels()),
           "photometric exports need 1 channel (Y) or 3 (linear Rec. 709 RGB)");
    const codec::Image mean = codec::SpatialMean(field);
    PatchMean out;
    out.patch = field.patch();
    out.nk = mean.width;
    out.nl = mean.height;
    out.luminance.resize(static_cast<size_t>(out.nk) * out.nl);
    out.coverage = internal::CellCoverage(out.nk, out.nl);
    for (int l = 0; l < out.nl; ++l)
      for (int k = 0; k < out.nk; ++k) {
        double y = 0.0;
        if (mean.channels == 1) {
          y = mean.at(k, l);
        } else {
          y = Luminance(mean.at(k, l, 0), mean.at(k, l, 1), mean.at(k, l, 2));
        }
        out.luminance[static_cast<size_t>(l) * out.nk + k] = y;
      }
    flux_lm_ += codec::TotalFlux(field).luminous_lm;
    patches_.push_back(std::move(out));
  }
}

double FarFieldIntensity::At(const Eigen::Vector3d& d) const {
  double total = 0.0;
  for (const PatchMean& p : patches_) {
    const double cos_theta = d.dot(p.patch.normal);
    if (cos_theta <= 0.0) continue;
    const double kappa = KappaFromMu(d.dot(p.patch.tangent));
    const double lambda = KappaFromMu(d.dot(p.patch.bitangent()));
    total += p.patch.area_m2() * cos_theta *
             internal::LookupDirection(p.luminance.data(), p.coverage.data(), p.nk, p.nl, kappa, lambda);
  }
  return total;
}

IntensityTable FarFieldTable(std::span<const codec::CompressedLightField* const> patches,
                             std::span<const std::string> names, const AngleGrid& grid,
                             const PhotometricFrame& frame) {
  grid.Validate();
  frame.Validate();
  const FarFieldIntensity intensity(patches, names);
  IntensityTable table;
  table.symmetry = Symmetry::kNone;
  table.c_deg = Steps(0.0, 360.0, grid.c_step_deg);
  table.c_deg.pop_back();  // C = 360 is C = 0
  table.gamma_deg = Steps(0.0, 180.0, grid.gamma_step_deg);
  table.candela.resize(table.c_deg.size() * table.gamma_deg.size());
  for (size_t c = 0; c < table.c_deg.size(); ++c)
    for (size_t g = 0; g < table.gamma_deg.size(); ++g)
      table.candela[c * table.gamma_deg.size() + g] =
          intensity.At(frame.Direction(table.c_deg[c], table.gamma_deg[g]));
  return table;
}

SymmetryReport DetectSymmetry(const IntensityTable& full, double tolerance) {
  NFP_CHECK(full.symmetry == Symmetry::kNone);
  SymmetryReport report;
  const size_t nc = full.c_deg.size(), ng = full.gamma_deg.size();
  double sum_sq = 0.0;
  for (double v : full.candela) sum_sq += v * v;
  // Plane index of C mirrored: 360 - C, and 180 - C (mod 360).
  auto plane_of = [&](double c) {
    c = std::fmod(c + 360.0, 360.0);
    return static_cast<size_t>(std::lround(c / (360.0 / static_cast<double>(nc)))) % nc;
  };
  double bilateral = 0.0, quadrilateral = 0.0;
  for (size_t c = 0; c < nc; ++c) {
    const size_t m1 = plane_of(360.0 - full.c_deg[c]);
    const size_t m2 = plane_of(180.0 - full.c_deg[c]);
    for (size_t g = 0; g < ng; ++g) {
      const double v = full.at(c, g);
      bilateral += std::pow(v - full.at(m1, g), 2) / 2.0;
      quadrilateral += std::pow(v - full.at(m2, g), 2) / 2.0;
    }
  }
  double rotational = 0.0;
  for (size_t g = 0; g < ng; ++g) {
    double mean = 0.0;
    for (size_t c = 0; c < nc; ++c) mean += full.at(c, g);
    mean /= static_cast<double>(nc);
    for (size_t c = 0; c < nc; ++c) rotational += std::pow(full.at(c, g) - mean, 2);
  }
  report.bilateral_relative_rms = RelativeRms(bilateral, sum_sq, full.candela.size());
  report.quadrilateral_relative_rms = RelativeRms(quadrilateral, sum_sq, full.candela.size());
  report.rotational_relative_rms = RelativeRms(rotational, sum_sq, full.candela.size());
  if (report.bilateral_relative_rms <= tolerance) {
    report.symmetry = Symmetry::kBilateral;
    if (report.quadrilateral_relative_rms <= tolerance) {
      report.symmetry = Symmetry::kQuadrilateral;
      if (report.rotational_relative_rms <= tolerance) report.symmetry = Symmetry::kRotational;
    }
  }
  return report;
}

IntensityTable ReduceToSymmetry(const IntensityTable& full, Symmetry symmetry) {
  NFP_CHECK(full.symmetry == Symmetry::kNone);
  if (symmetry == Symmetry::kNone) return full;
  const size_t nc = full.c_deg.size(), ng = full.gamma_deg.size();
  const double step = 360.0 / static_cast<double>(nc);
  const double last = symmetry == Symmetry::kBilateral ? 180.0 : symmetry == Symmetry::kQuadrilateral ? 90.0 : 0.0;
  IntensityTable out;
  out.symmetry = symmetry;
  out.gamma_deg = full.gamma_deg;
  out.c_deg = symmetry == Symmetry::kRotational ? std::vector<double>{0.0} : Steps(0.0, last, step);
  out.candela.assign(out.c_deg.size() * ng, 0.0);
  std::vector<int> count(out.c_deg.size(), 0);
  // Every full plane adds to the stored plane it folds onto: the mean of its
  // mirror images (rotational: the mean over all planes).
  for (size_t c = 0; c < nc; ++c) {
    const double folded = FoldC(full.c_deg[c], symmetry);
    const size_t target = static_cast<size_t>(std::lround(folded / step));
    NFP_CHECK_LT(target, out.c_deg.size());
    for (size_t g = 0; g < ng; ++g) out.candela[target * ng + g] += full.at(c, g);
    ++count[target];
  }
  for (size_t c = 0; c < out.c_deg.size(); ++c)
    for (size_t g = 0; g < ng; ++g) out.candela[c * ng + g] /= count[c];
  return out;
}

double TableFlux(const IntensityTable& table) {
  const std::vector<double>& g = table.gamma_deg;
  // Integral over gamma of the plane at C, linear between gamma samples,
  // times sin(gamma), exactly per interval.
  auto plane_integral = [&](double c) {
    double sum = 0.0;
    for (size_t i = 0; i + 1 < g.size(); ++i) {
      const double a = g[i] * kDeg, b = g[i + 1] * kDeg, h = b - a;
      const double ia = table.Interpolate(c, g[i]), ib = table.Interpolate(c, g[i + 1]);
      sum += ia * (std::cos(a) - std::cos(b)) + (ib - ia) / h * (std::sin(b) - std::sin(a) - h * std::cos(b));
    }
    return sum;
  };
  if (table.symmetry == Symmetry::kRotational || table.c_deg.size() == 1)
    return 2.0 * std::numbers::pi * plane_integral(0.0);
  // The stored planes unfolded over the circle; linear in C between them,
  // so the trapezoid rule is exact.
  std::vector<double> planes;
  for (double c : table.c_deg) {
    planes.push_back(c);
    if (table.symmetry != Symmetry::kNone) planes.push_back(360.0 - c);
    if (table.symmetry == Symmetry::kQuadrilateral) {
      planes.push_back(180.0 - c);
      planes.push_back(180.0 + c);
    }
  }
  for (double& c : planes) c = std::fmod(c + 360.0, 360.0);
  std::sort(planes.begin(), planes.end());
  planes.erase(std::unique(planes.begin(), planes.end(), [](double a, double b) { return std::abs(a - b) < 1e-9; }),
               planes.end());
  std::vector<double> value(planes.size());
  for (size_t i = 0; i < planes.size(); ++i) value[i] = plane_integral(planes[i]);
  double sum = 0.0;
  for (size_t i = 0; i < planes.size(); ++i) {
    const size_t j = (i + 1) % planes.size();
    const double width = (j == 0 ? planes[0] + 360.0 : planes[j]) - planes[i];
    sum += 0.5 * (value[i] + value[j]) * width;
  }
  return sum * kDeg;
}

}  // namespace nfp::photometry
