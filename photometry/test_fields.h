// Light fields with closed-form photometry for the photometry tests.
#pragma once

#include <functional>

#include "nfp/codec/codec.h"
#include "nfp/core/grid.h"
#include "nfp/core/patch.h"

namespace nfp::photometry::testing {

// The opening of the lamp scene: 0.6 m x 0.3 m, normal down, T = +x, B = -y.
inline Patch OpeningPatch() {
  Patch p;
  p.name = "opening";
  p.origin = {-0.3, 0.15, 0.0};
  p.tangent = Eigen::Vector3d::UnitX();
  p.normal = -Eigen::Vector3d::UnitZ();
  p.width_m = 0.6;
  p.height_m = 0.3;
  return p;
}

// One channel of luminance L(u, v, mu_x, mu_y) at each cell centre, times
// the cell's share inside the direction disk (the box filter of a field
// that is 0 outside it, to the accuracy of a cell-centre rule). Encoded
// losslessly.
inline codec::CompressedLightField EncodeField(const GridShape& shape, const Patch& patch,
                                               const std::function<double(double, double, double, double)>& radiance) {
  LightField field(shape, 1);
  for (int l = 0; l < shape.nl(); ++l)
    for (int k = 0; k < shape.nk(); ++k) {
      // 256^2 points: a different, finer rule than the exporter's 64^2.
      const double share = DiskCoverage(double(k) / shape.nk(), double(k + 1) / shape.nk(), double(l) / shape.nl(),
                                        double(l + 1) / shape.nl(), 256);
      const double mx = MuFromKappa((k + 0.5) / shape.nk()), my = MuFromKappa((l + 0.5) / shape.nl());
      for (int v = 0; v < shape.nv(); ++v)
        for (int u = 0; u < shape.nu(); ++u)
          field.at(u, v, k, l) = static_cast<float>(
              share * radiance((u + 0.5) / shape.nu(), (v + 0.5) / shape.nv(), mx, my));
    }
  codec::EncodeOptions options;
  options.patch = patch;
  options.units = "cd/m^2";
  return codec::CompressedLightField::Encode(field, options);
}

}  // namespace nfp::photometry::testing
