#include "nfp/photometry/illuminance.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "nfp/core/error.h"
#include "test_fields.h"

namespace nfp::photometry {
namespace {

constexpr double kLuminance = 1000.0;  // cd/m^2

// Illuminance at distance h straight under the corner of a Lambertian
// rectangle a x b of luminance L, receiver parallel to it: pi L times the
// configuration factor of a differential area to a parallel rectangle at
// its corner (Howell's catalogue, B-3):
// F = 1/(2 pi) [A/sqrt(1+A^2) atan(B/sqrt(1+A^2)) + B/sqrt(1+B^2) atan(A/sqrt(1+B^2))], A = a/h, B = b/h.
double CornerIlluminance(double a, double b, double h) {
  const double x = a / h, y = b / h;
  const double f = (x / std::sqrt(1 + x * x) * std::atan(y / std::sqrt(1 + x * x)) +
                    y / std::sqrt(1 + y * y) * std::atan(x / std::sqrt(1 + y * y))) /
                   (2 * std::numbers::pi);
  return std::numbers::pi * kLuminance * f;
}

// Under a point (px, py) of the plane of a rectangle [0, w] x [0, h]: the
// sum of four corner rectangles.
double RectangleIlluminance(double w, double hgt, double px, double py, double h) {
  double e = 0.0;
  for (double a : {px, w - px})
    for (double b : {py, hgt - py}) e += CornerIlluminance(a, b, h);
  return e;
}

TEST(NearFieldIlluminance, LambertianOpeningMatchesTheClosedForm) {
  const Patch patch = testing::OpeningPatch();  // x in [-0.3, 0.3], y in [-0.15, 0.15], z = 0, facing -z
  const auto field = testing::EncodeField(MakeGridShape(16, 16, 32, 32), patch, [](double, double, double, double) {
    return kLuminance;
  });
  const codec::CompressedLightField* patches[] = {&field};
  const std::string names[] = {"lambertian.wlf"};
  const NearFieldIlluminance near_field(patches, names);
  const FarFieldIntensity far_field(patches, names);
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  struct Case {
    double x, y, h;
  };
  // From a quarter of the opening's length to ten times it, under the centre
  // and under a corner and beyond an edge.
  for (const Case& c : {Case{0, 0, 0.15}, Case{0, 0, 0.6}, Case{0, 0, 6.0}, Case{0.3, 0.15, 0.15},
                        Case{0.1, -0.05, 0.3}}) {
    const double expected = RectangleIlluminance(0.6, 0.3, c.x + 0.3, c.y + 0.15, c.h);
    const double e = near_field.At({c.x, c.y, -c.h}, up);
    // Midpoint rule on 32 x 32 points of the opening: its error falls as
    // the square of the spacing (19 mm) over the distance; measured 0.02 %
    // at 0.15 m. The directions stay off the rim (at most 64 degrees), where
    // the lookup of a constant field is exact.
    EXPECT_NEAR(e, expected, 1e-3 * expected) << c.x << " " << c.y << " " << c.h;
    // The inverse-square law from the centre: right far away (the closed
    // forms differ by +0.21 % at 10x the length), wrong near.
    const double far = InverseSquareIlluminance(far_field, Eigen::Vector3d::Zero(), {c.x, c.y, -c.h}, up);
    if (c.h >= 6.0) {
      EXPECT_NEAR(far, expected, 3e-3 * expected);
    }
  }
  // Under the centre at 0.25x the length the point source overestimates
  // many times over (closed forms: 8000 lx against 2103 lx, 3.8 times).
  const double at_quarter = RectangleIlluminance(0.6, 0.3, 0.3, 0.15, 0.15);
  EXPECT_GT(InverseSquareIlluminance(far_field, Eigen::Vector3d::Zero(), {0, 0, -0.15}, up), 3.5 * at_quarter);
}

TEST(NearFieldIlluminance, ValidatesOptionsAndPlane) {
  IlluminanceOptions options;
  options.subsamples = 0;
  EXPECT_THROW(options.Validate(), Error);
  ReceiverPlane plane;
  plane.v_axis = plane.u_axis;
  EXPECT_THROW(plane.Validate(), Error);
  plane = ReceiverPlane{};
  plane.nx = 0;
  EXPECT_THROW(plane.Validate(), Error);
}

}  // namespace
}  // namespace nfp::photometry
