// The grid a capture supports: the rules of grid_support.h against cameras
// placed by hand, where spacing, footprint and the resulting sizes are known
// in closed form.
#include "nfp/resample/grid_support.h"

#include <gtest/gtest.h>

#include <cmath>

#include "nfp/core/error.h"

namespace nfp::resample {
namespace {

// A patch 0.256 m x 0.128 m centred on the origin, facing +z.
Patch TestPatch() {
  Patch p;
  p.name = "test";
  p.origin = {-0.128, -0.064, 0};
  p.tangent = {1, 0, 0};
  p.normal = {0, 0, 1};
  p.width_m = 0.256;
  p.height_m = 0.128;
  return p;
}

// Cameras `distance` from the patch centre, on a ring at polar angle `polar`
// spaced `step` radians apart in azimuth, plus one on the axis; fx pixels.
calibration::Calibration Ring(double distance, double polar, int count, double fx) {
  calibration::Calibration c;
  c.camera.fx = c.camera.fy = fx;
  auto add = [&c](const Eigen::Vector3d& centre) {
    calibration::PositionCalibration p;
    p.index = static_cast<int>(c.positions.size());
    p.used = true;
    // camera_from_luminaire with its centre at `centre`: t = -R c with R = I.
    p.camera_from_luminaire.translation = -centre;
    c.positions.push_back(p);
  };
  for (int i = 0; i < count; ++i) {
    const double a = 2 * M_PI * i / count;
    add(distance * Eigen::Vector3d(std::sin(polar) * std::cos(a), std::sin(polar) * std::sin(a), std::cos(polar)));
  }
  return c;
}

TEST(GridSupport, SpacingFootprintAndRaysOfCamerasPlacedByHand) {
  // 36 cameras on a ring 60 deg from the patch normal: neighbours 10 deg
  // apart in azimuth, sin(60 deg) * 10 deg apart as seen from the centre.
  const double polar = M_PI / 3;
  const calibration::Calibration c = Ring(2.0, polar, 36, 1000.0);
  const CaptureSampling s = MeasureCaptureSampling(c, TestPatch());
  EXPECT_EQ(s.cameras, 36);
  const double chord = 2 * std::asin(std::sin(polar) * std::sin(M_PI / 36));  // the angle between neighbours
  EXPECT_NEAR(s.camera_spacing_rad, chord, 1e-12);
  EXPECT_NEAR(s.pixel_footprint_m, 2.0 / 1000.0, 1e-15);  // D / fx
  // Each sees the 0.256 x 0.128 m patch foreshortened by cos 60 deg, in 2 mm pixels.
  EXPECT_NEAR(s.rays, 36 * 0.256 * 0.128 * 0.5 / (0.002 * 0.002), 1e-6);
}

TEST(GridSupport, UnusedAndBackFacingPositionsDoNotCount) {
  calibration::Calibration c = Ring(2.0, M_PI / 2 - 0.1, 36, 1000.0);
  for (size_t i = 1; i < c.positions.size(); i += 2) c.positions[i].used = false;  // every other one
  EXPECT_EQ(MeasureCaptureSampling(c, TestPatch()).cameras, 18);
  calibration::Calibration behind = Ring(2.0, M_PI - 0.3, 36, 1000.0);  // all behind the patch
  EXPECT_THROW(MeasureCaptureSampling(behind, TestPatch()), Error);
  behind.positions[0] = c.positions[0];  // one camera in front: rays, no spacing
  const CaptureSampling one = MeasureCaptureSampling(behind, TestPatch());
  EXPECT_EQ(one.cameras, 1);
  EXPECT_EQ(one.camera_spacing_rad, 0.0);
  EXPECT_GT(one.rays, 0.0);
}

TEST(GridSupport, OneRayPerCellAtMost) {
  // 1 mm pixels: spatial at most 256 x 128; 2^20 rays: then halved to 2^20
  // cells by CapGrid's rule, which balances the spatial and direction pairs.
  const CaptureSampling s{.cameras = 80, .camera_spacing_rad = 0.25, .pixel_footprint_m = 0.001, .rays = 1 << 20};
  const GridSupport g = SupportedGrid(s, TestPatch());
  EXPECT_EQ(g.finest.samples(), 1 << 20);
  EXPECT_EQ(g.finest, (GridShape{{32, 32, 32, 32}}));
  // Few rays of coarse pixels: the footprint limits space first (0.256 / 0.064 = 4, 0.128 / 0.064 = 2).
  const GridSupport coarse = SupportedGrid({.cameras = 4, .camera_spacing_rad = 1, .pixel_footprint_m = 0.064, .rays = 1 << 12}, TestPatch());
  EXPECT_EQ(coarse.finest, (GridShape{{4, 2, 16, 32}}));  // kappa halved first
  EXPECT_LE(coarse.finest.samples(), 1 << 12);
}

TEST(GridSupport, CapHalvesTheFinerPairAndKeepsThePatchAspect) {
  const Patch patch = TestPatch();  // 2:1
  // 256x128x8x8 = 2^21 cells down to 2^16: spatial only (it has more cells
  // than the angular pair's 64), the cells as square as halving allows
  // (1 mm, then u and v in turn): 32x32 of 8 x 4 mm.
  EXPECT_EQ(CapGrid(GridShape{{256, 128, 8, 8}}, 1 << 16, patch), (GridShape{{32, 32, 8, 8}}));
  // 16x8x16x8 to 512: u (16 mm cells, as v's: u on a tie), kappa, v, kappa, u.
  EXPECT_EQ(CapGrid(GridShape{{16, 8, 16, 8}}, 512, patch), (GridShape{{4, 4, 4, 8}}));
  EXPECT_EQ(CapGrid(GridShape{{16, 8, 16, 8}}, 1 << 14, patch), (GridShape{{16, 8, 16, 8}}));  // already small enough
  EXPECT_EQ(CapGrid(GridShape{{2, 1, 2, 2}}, 1, patch), (GridShape{{1, 1, 1, 1}}));
}

TEST(GridSupport, AFinerRequestIsNamedAxisByAxis) {
  GridSupport g;
  g.finest = GridShape{{64, 32, 8, 8}};
  g.sampling.rays = 1e6;
  EXPECT_EQ(FinerThanSupported(GridShape{{32, 32, 8, 8}}, g), "");
  EXPECT_EQ(FinerThanSupported(GridShape{{16, 16, 32, 32}}, g), "kappa 32 asked, 8 supported, lambda 32 asked, 8 supported");
  EXPECT_EQ(FinerThanSupported(GridShape{{128, 32, 8, 8}}, g), "u 128 asked, 64 supported");
  g.sampling.rays = 1000;
  EXPECT_EQ(FinerThanSupported(GridShape{{4, 4, 8, 8}}, g), "1024 cells for 1000 pixel rays");
}

}  // namespace
}  // namespace nfp::resample
