#include "nfp/core/synthetic.h"

#include <cmath>
#include <numbers>
#include <random>

#include "nfp/core/error.h"

namespace nfp {
namespace {

// Radiance (RGB) of the lamp for a ray leaving the patch at (u, v) with
// direction cosines (mx, my), mx^2 + my^2 < 1.
std::array<double, 3> LampRadiance(const BaffledLampOptions& o, double u, double v, double mx,
                                   double my) {
  const double cos_theta = std::sqrt(1.0 - mx * mx - my * my);
  // Trace the ray back into the luminaire to the blades' depth.
  const double u_deep = u - mx / cos_theta * o.blade_depth;
  const double v_deep = v - my / cos_theta * o.blade_depth;
  const double spacing = 1.0 / o.blades;
  const bool same_gap = std::floor(u / spacing) == std::floor(u_deep / spacing);
  // Two tubes along u, seen through a diffuser: a profile over v.
  const double tube = 0.55 + 0.45 * std::pow(std::cos(2.0 * std::numbers::pi * (v_deep - 0.25)), 2);
  const double inside = (v_deep >= 0.0 && v_deep <= 1.0) ? tube : 0.15;
  if (same_gap) {
    const double l = o.luminance_cd_m2 * inside;
    return {1.08 * l, 1.0 * l, 0.82 * l};  // warm white
  }
  const double l = o.luminance_cd_m2 * o.blade_luminance_ratio * inside;
  return {0.92 * l, 1.0 * l, 1.12 * l};  // cooler reflection in the blades
}

}  // namespace

Patch BaffledLampPatch() {
  Patch patch;
  patch.name = "lamp_opening";
  patch.width_m = 0.6;
  patch.height_m = 0.3;
  patch.origin = Eigen::Vector3d(-0.3, -0.15, 0.0);
  patch.normal = -Eigen::Vector3d::UnitZ();  // a ceiling lamp shines down
  patch.tangent = Eigen::Vector3d::UnitX();
  return patch;
}

LightField BaffledLampLightField(const GridShape& shape, int channels,
                                 const BaffledLampOptions& options) {
  if (channels != 1 && channels != 3) {
    throw Error({.field = "channels", .value = std::to_string(channels), .rule = "must be 1 or 3"});
  }
  LightField field(shape, channels);
  const int s = std::max(1, options.subsamples_per_axis);
  const double inv = 1.0 / (double(s) * s * s * s);
  for (int l = 0; l < shape.nl(); ++l) {
    for (int k = 0; k < shape.nk(); ++k) {
      for (int v = 0; v < shape.nv(); ++v) {
        for (int u = 0; u < shape.nu(); ++u) {
          std::array<double, 3> sum = {0, 0, 0};
          for (int sl = 0; sl < s; ++sl) {
            const double my = 2.0 * (l + (sl + 0.5) / s) / shape.nl() - 1.0;
            for (int sk = 0; sk < s; ++sk) {
              const double mx = 2.0 * (k + (sk + 0.5) / s) / shape.nk() - 1.0;
              if (mx * mx + my * my >= 1.0) continue;
              for (int sv = 0; sv < s; ++sv) {
                const double pv = (v + (sv + 0.5) / s) / shape.nv();
                for (int su = 0; su < s; ++su) {
                  const double pu = (u + (su + 0.5) / s) / shape.nu();
                  const auto rgb = LampRadiance(options, pu, pv, mx, my);
                  for (int c = 0; c < 3; ++c) sum[c] += rgb[c];
                }
              }
            }
          }
          if (channels == 3) {
            for (int c = 0; c < 3; ++c) field.at(u, v, k, l, c) = static_cast<float>(sum[c] * inv);
          } else {
            const double y = Luminance(sum[0], sum[1], sum[2]);
            field.at(u, v, k, l, 0) = static_cast<float>(y * inv);
          }
        }
      }
    }
  }
  return field;
}

LightField LambertianPanelLightField(const GridShape& shape, int channels, double luminance_cd_m2) {
  LightField field(shape, channels);
  for (int l = 0; l < shape.nl(); ++l) {
    for (int k = 0; k < shape.nk(); ++k) {
      const double coverage = DiskCoverage(double(k) / shape.nk(), double(k + 1) / shape.nk(),
                                           double(l) / shape.nl(), double(l + 1) / shape.nl(), 64);
      const float value = static_cast<float>(luminance_cd_m2 * coverage);
      for (int c = 0; c < channels; ++c) {
        for (int v = 0; v < shape.nv(); ++v) {
          for (int u = 0; u < shape.nu(); ++u) field.at(u, v, k, l, c) = value;
        }
      }
    }
  }
  return field;
}

LightField RandomLightField(const GridShape& shape, int channels, uint64_t seed, float lo, float hi) {
  LightField field(shape, channels);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> dist(lo, hi);
  for (float& x : field.data()) x = dist(rng);
  return field;
}

}  // namespace nfp
