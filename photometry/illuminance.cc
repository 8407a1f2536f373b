#include "nfp/photometry/illuminance.h"

#include <cmath>
#include <numbers>

#include "angular_lookup.h"
#include "nfp/codec/slice.h"
#include "nfp/core/error.h"
#include "nfp/core/grid.h"
#include "fail.h"
#include "parallel.h"

namespace nfp::photometry {
namespace {

using internal::Fail;

}  // namespace

void IlluminanceOptions::Validate() const {
  if (subsamples < 1 || subsamples > 64) Fail("", "--subsamples", std::to_string(subsamples), "must be 1 to 64");
  if (threads < 0) Fail("", "--threads", std::to_string(threads), "must be 0 (all cores) or more");
}

void ReceiverPlane::Validate(const std::string& field) const {
  if (!origin.allFinite() || !u_axis.allFinite() || !v_axis.allFinite())
    Fail("", field, "", "origin and axes must be finite");
  if (std::abs(u_axis.norm() - 1) > 1e-9 || std::abs(v_axis.norm() - 1) > 1e-9 || std::abs(u_axis.dot(v_axis)) > 1e-9)
    Fail("", field, "", "U and V must be orthogonal unit vectors");
  if (!(width_m > 0 && height_m > 0 && std::isfinite(width_m) && std::isfinite(height_m)))
    Fail("", "--size", std::to_string(width_m) + "x" + std::to_string(height_m), "must be positive");
  if (nx < 1 || ny < 1 || nx > 4096 || ny > 4096)
    Fail("", "--resolution", std::to_string(nx) + "x" + std::to_string(ny), "each must be 1 to 4096");
}

Eigen::Vector3d ReceiverPlane::Point(int i, int j) const {
  return origin + (i + 0.5) / nx * width_m * u_axis + (j + 0.5) / ny * height_m * v_axis;
}

std::vector<Eigen::Vector3d> ReceiverPlane::Points() const {
  std::vector<Eigen::Vector3d> out;
  out.reserve(static_cast<size_t>(nx) * ny);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) out.push_back(Point(i, j));
  return out;
}

NearFieldIlluminance::NearFieldIlluminance(std::span<const codec::CompressedLightField* const> patches,
                                           std::span<const std::string> names, const IlluminanceOptions& options)
    : options_(options) {
  options.Validate();
  NFP_CHECK_EQ(patches.size(), names.size());
  if (patches.empty()) Fail("", "patches", "0", "a luminaire needs at least one .wlf");
  for (size_t p = 0; p < patches.size(); ++p) {
    const codec::CompressedLightField& field = *patches[p];
    if (field.units() != "cd/m^2")
      Fail(names[p], "units", field.units(), "illuminance needs luminance in cd/m^2 (this .wlf has no photometric units)");
    if (field.channels() != 1 && field.channels() != 3)
      Fail(names[p], "channels", std::to_string(field.channels()), "illuminance needs 1 channel (Y) or 3 (RGB)");
    PatchImages im;
    im.patch = field.patch();
    im.nu = field.shape().nu();
    im.nv = field.shape().nv();
    im.nk = field.shape().nk();
    im.nl = field.shape().nl();
    const size_t angular = static_cast<size_t>(im.nk) * im.nl;
    im.luminance.resize(static_cast<size_t>(im.nu) * im.nv * angular);
    for (int v = 0; v < im.nv; ++v)
      for (int u = 0; u < im.nu; ++u) {
        const codec::Image slice = codec::PositionalSlice(field, (u + 0.5) / im.nu, (v + 0.5) / im.nv);
        double* out = &im.luminance[(static_cast<size_t>(v) * im.nu + u) * angular];
        for (size_t i = 0; i < angular; ++i) {
          const float* px = &slice.data[i * slice.channels];
          out[i] = slice.channels == 1 ? px[0] : Luminance(px[0], px[1], px[2]);
        }
      }
    im.coverage = internal::CellCoverage(im.nk, im.nl);
    patches_.push_back(std::move(im));
  }
}

double NearFieldIlluminance::At(const Eigen::Vector3d& x, const Eigen::Vector3d& n) const {
  double total = 0.0;
  const int s = options_.subsamples;
  for (const PatchImages& p : patches_) {
    const Eigen::Vector3d t = p.patch.tangent, b = p.patch.bitangent(), normal = p.patch.normal;
    const size_t angular = static_cast<size_t>(p.nk) * p.nl;
    const double da = p.patch.area_m2() / (double(p.nu) * p.nv * s * s);
    double sum = 0.0;
    for (int v = 0; v < p.nv; ++v)
      for (int u = 0; u < p.nu; ++u) {
        const double* image = &p.luminance[(static_cast<size_t>(v) * p.nu + u) * angular];
        for (int sv = 0; sv < s; ++sv)
          for (int su = 0; su < s; ++su) {
            const Eigen::Vector3d point =
                p.patch.PointAt((u + (su + 0.5) / s) / p.nu, (v + (sv + 0.5) / s) / p.nv);
            const Eigen::Vector3d r = x - point;
            const double r2 = r.squaredNorm();
            const double inv_r = 1.0 / std::sqrt(r2);
            const Eigen::Vector3d d = r * inv_r;
            const double cos_out = d.dot(normal), cos_in = -d.dot(n);
            if (cos_out <= 0.0 || cos_in <= 0.0) continue;
            const double radiance = internal::LookupDirection(image, p.coverage.data(), p.nk, p.nl,
                                                              KappaFromMu(d.dot(t)), KappaFromMu(d.dot(b)));
            sum += radiance * cos_out * cos_in / r2;
          }
      }
    total += sum * da;
  }
  return total;
}

std::vector<double> NearFieldIlluminance::At(std::span<const Eigen::Vector3d> points, const Eigen::Vector3d& n) const {
  std::vector<double> out(points.size());
  internal::ParallelFor(points.size(), options_.threads, [&](size_t i) { out[i] = At(points[i], n); });
  return out;
}

double InverseSquareIlluminance(const FarFieldIntensity& intensity, const Eigen::Vector3d& centre,
                                const Eigen::Vector3d& x, const Eigen::Vector3d& n) {
  const Eigen::Vector3d r = x - centre;
  const double r2 = r.squaredNorm();
  const Eigen::Vector3d d = r / std::sqrt(r2);
  const double cos_in = -d.dot(n);
  return cos_in > 0.0 ? intensity.At(d) * cos_in / r2 : 0.0;
}

double InverseSquareIlluminance(const IntensityTable& table, const PhotometricFrame& frame,
                                const Eigen::Vector3d& centre, const Eigen::Vector3d& x, const Eigen::Vector3d& n) {
  const Eigen::Vector3d r = x - centre;
  const double r2 = r.squaredNorm();
  const Eigen::Vector3d d = r / std::sqrt(r2);
  const double cos_in = -d.dot(n);
  if (cos_in <= 0.0) return 0.0;
  const double gamma = std::acos(std::clamp(d.dot(frame.nadir), -1.0, 1.0)) * 180.0 / std::numbers::pi;
  const double c = std::atan2(d.dot(frame.c90()), d.dot(frame.c0)) * 180.0 / std::numbers::pi;
  return table.Interpolate(c, gamma) * cos_in / r2;
}

}  // namespace nfp::photometry
