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

TEST(GridSupport, SpacingAndFootprintOfCamerasPlacedByHand) {
  // 36 cameras on the equator (90 deg polar): neighbours 10 deg apart.
  const calibration::Calibration c = Ring(2.0, M_PI / 2, 36, 1000.0);
  const CaptureSampling s = MeasureCaptureSampling(c, TestPatch());
  EXPECT_EQ(s.cameras, 36);
  EXPECT_NEAR(s.camera_spacing_rad, 10.0 * M_PI / 180.0, 1e-12);
  EXPECT_NEAR(s.pixel_footprint_m, 2.0 / 1000.0, 1e-15);  // D / fx
}

TEST(GridSupport, UnusedPositionsDoNotCount) {
  calibration::Calibration c = Ring(2.0, M_PI / 2, 36, 1000.0);
  for (size_t i = 1; i < c.positions.size(); i += 2) c.positions[i].used = false;  // every other one
  EXPECT_NEAR(MeasureCaptureSampling(c, TestPatch()).camera_spacing_rad, 20.0 * M_PI / 180.0, 1e-12);
  for (auto& p : c.positions) p.used = false;
  c.positions[0].used = true;
  EXPECT_THROW(MeasureCaptureSampling(c, TestPatch()), Error);
}

TEST(GridSupport, TheRulesInClosedForm) {
  const CaptureSampling s{.cameras = 80, .camera_spacing_rad = 0.25, .pixel_footprint_m = 0.001};
  // Patch plane: spatial 0.256 / 0.001 = 256 and 0.128 / 0.001 = 128 cells;
  // directions 2 / 0.25 = 8 cells (one camera per cell at the disk's centre).
  GridSupport g = SupportedGrid(s, TestPatch(), 0.0);
  EXPECT_EQ(g.finest, (GridShape{{256, 128, 8, 8}}));
  EXPECT_FALSE(g.angular_from_depth);
  // Light from 5 cm: 2 * 0.05 / 0.001 = 100 cells, rounded down to 64.
  g = SupportedGrid(s, TestPatch(), 0.05);
  EXPECT_EQ(g.finest, (GridShape{{256, 128, 64, 64}}));
  EXPECT_TRUE(g.angular_from_depth);
  // A depth too shallow to beat the cameras leaves them the limit: 2 * 0.003 / 0.001 = 6 < 8.
  g = SupportedGrid(s, TestPatch(), 0.003);
  EXPECT_EQ(g.finest.nk(), 8);
  EXPECT_FALSE(g.angular_from_depth);
  // Sparse cameras far away: never below 2 directions per axis, 1 cell per spatial axis.
  g = SupportedGrid({.cameras = 3, .camera_spacing_rad = 2.0, .pixel_footprint_m = 1.0}, TestPatch(), 0.0);
  EXPECT_EQ(g.finest, (GridShape{{1, 1, 2, 2}}));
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
  EXPECT_EQ(FinerThanSupported(GridShape{{32, 32, 8, 8}}, g), "");
  EXPECT_EQ(FinerThanSupported(GridShape{{16, 16, 32, 32}}, g), "kappa 32 asked, 8 supported, lambda 32 asked, 8 supported");
  EXPECT_EQ(FinerThanSupported(GridShape{{128, 32, 8, 8}}, g), "u 128 asked, 64 supported");
}

}  // namespace
}  // namespace nfp::resample
