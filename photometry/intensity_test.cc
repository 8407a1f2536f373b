#include "nfp/photometry/intensity.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "nfp/codec/photometry.h"
#include "nfp/core/error.h"
#include "test_fields.h"

namespace nfp::photometry {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kLuminance = 1000.0;  // cd/m^2

IntensityTable TableOf(const codec::CompressedLightField& field, const AngleGrid& grid = {}) {
  const codec::CompressedLightField* patches[] = {&field};
  const std::string names[] = {"test.wlf"};
  return FarFieldTable(patches, names, grid, PhotometricFrame{});
}

// A Lambertian opening: I(gamma) = L W H cos(gamma) exactly, whatever C.
TEST(FarFieldTable, LambertianOpeningIsCosineLaw) {
  const Patch patch = testing::OpeningPatch();
  const auto field = testing::EncodeField(MakeGridShape(4, 4, 32, 32), patch, [](double, double, double, double) {
    return kLuminance;
  });
  const IntensityTable table = TableOf(field);
  ASSERT_EQ(table.c_deg.size(), 72u);
  ASSERT_EQ(table.gamma_deg.size(), 73u);
  const double peak = kLuminance * patch.area_m2();
  // Inside the disk the bilinear blend of equal cell means is exact up to
  // float32 storage (1e-6); next to the rim it divides each cell's value by
  // the exporter's 64^2-point estimate of its share inside, the field's
  // by a 256^2-point one: the shares differ by up to ~1 % of a rim cell
  // (measured max 0.6 % of the peak beyond 70 degrees).
  constexpr double kInteriorTolerance = 1e-6;
  constexpr double kRimTolerance = 0.01;
  for (size_t c = 0; c < table.c_deg.size(); ++c)
    for (size_t g = 0; g < table.gamma_deg.size(); ++g) {
      const double gamma = table.gamma_deg[g];
      const double expected = gamma < 90.0 ? peak * std::cos(gamma * kDeg) : 0.0;
      const double tolerance = gamma <= 60.0 ? kInteriorTolerance : kRimTolerance;
      EXPECT_NEAR(table.at(c, g), expected, tolerance * peak) << "C " << table.c_deg[c] << " gamma " << gamma;
    }
  // Flux of the table against pi L W H: linear interpolation of cos(gamma)
  // over h = 2.5 degrees is off by at most h^2 / 8 of the peak, so the
  // flux by at most h^2 / 4 of pi L W H (4.8e-4), plus the rim term above
  // over the last 20 degrees.
  const double h = 2.5 * kDeg;
  EXPECT_NEAR(TableFlux(table), std::numbers::pi * peak, (h * h / 4 + 2e-3) * std::numbers::pi * peak);
  EXPECT_NEAR(codec::TotalFlux(field).luminous_lm, std::numbers::pi * peak, 2e-3 * std::numbers::pi * peak);
}

// The table's directions: C0 is +x (the patch's tangent), C90 +y (the
// patch's bitangent is -y), gamma 0 straight down.
TEST(FarFieldTable, OrientationFollowsTheFrame) {
  const Patch patch = testing::OpeningPatch();
  // Brighter towards +mu_x (+x) and towards -mu_y (+y).
  const auto field = testing::EncodeField(MakeGridShape(2, 2, 32, 32), patch, [](double, double, double mx, double my) {
    return kLuminance * (1.0 + 0.8 * mx - 0.4 * my);
  });
  const IntensityTable table = TableOf(field);
  const size_t g45 = 18;  // 45 degrees
  ASSERT_DOUBLE_EQ(table.gamma_deg[g45], 45.0);
  EXPECT_GT(table.at(0, g45), table.at(36, g45));   // C0 (+x) against C180
  EXPECT_GT(table.at(18, g45), table.at(54, g45));  // C90 (+y) against C270
  // At the centre of a cell row the blend is exact: compare with the law.
  const double mx = std::sin(45 * kDeg);
  EXPECT_NEAR(table.at(0, g45), kLuminance * (1 + 0.8 * mx) * patch.area_m2() * std::cos(45 * kDeg),
              0.02 * table.MaxCandela());
}

struct SymmetryCase {
  const char* name;
  std::function<double(double, double)> radiance;  // of (mu_x, mu_y)
  Symmetry expected;
};

class DetectSymmetryTest : public ::testing::TestWithParam<SymmetryCase> {};

TEST_P(DetectSymmetryTest, FindsTheLargestSymmetryTheDataHave) {
  const SymmetryCase& c = GetParam();
  // A square patch, so the rectangle does not break the symmetries itself.
  Patch patch = testing::OpeningPatch();
  patch.height_m = patch.width_m;
  const auto field = testing::EncodeField(MakeGridShape(2, 2, 32, 32), patch,
                                          [&](double, double, double mx, double my) { return c.radiance(mx, my); });
  const IntensityTable full = TableOf(field);
  // 1 %: the cell grid's own asymmetry is far below (the Nusselt grid is
  // symmetric about both axes, and rotational fields are resolved to about
  // 0.3 % RMS by 32^2 cells); the broken cases break it by 5 % or more.
  const SymmetryReport report = DetectSymmetry(full, 0.01);
  EXPECT_EQ(report.symmetry, c.expected) << "bilateral " << report.bilateral_relative_rms << " quadrilateral "
                                         << report.quadrilateral_relative_rms << " rotational "
                                         << report.rotational_relative_rms;
  // Reducing and interpolating back keeps the flux (the mean of mirror
  // images is flux-neutral) and, for a symmetric field, the values.
  const IntensityTable reduced = ReduceToSymmetry(full, report.symmetry);
  EXPECT_NEAR(TableFlux(reduced), TableFlux(full), 1e-9 * TableFlux(full));
  double max_diff = 0.0;
  for (size_t i = 0; i < full.c_deg.size(); ++i)
    for (size_t g = 0; g < full.gamma_deg.size(); ++g)
      max_diff = std::max(max_diff, std::abs(reduced.Interpolate(full.c_deg[i], full.gamma_deg[g]) - full.at(i, g)));
  EXPECT_LT(max_diff, 0.05 * full.MaxCandela());
}

INSTANTIATE_TEST_SUITE_P(
    Fields, DetectSymmetryTest,
    ::testing::Values(SymmetryCase{"lambertian", [](double, double) { return kLuminance; }, Symmetry::kRotational},
                      SymmetryCase{"radial", [](double mx, double my) { return kLuminance * (1 + mx * mx + my * my); },
                                   Symmetry::kRotational},
                      SymmetryCase{"two_planes", [](double mx, double) { return kLuminance * (1 + 2 * mx * mx); },
                                   Symmetry::kQuadrilateral},
                      SymmetryCase{"c0_plane", [](double mx, double) { return kLuminance * (1 + 0.5 * mx); },
                                   Symmetry::kBilateral},
                      SymmetryCase{"none", [](double mx, double my) { return kLuminance * (1 + 0.5 * mx + 0.3 * my); },
                                   Symmetry::kNone}),
    [](const ::testing::TestParamInfo<SymmetryCase>& param_info) { return std::string(param_info.param.name); });

TEST(FarFieldTable, RefusesNonPhotometricUnitsAndBadAngles) {
  const Patch patch = testing::OpeningPatch();
  LightField dense(MakeGridShape(2, 2, 4, 4), 1);
  codec::EncodeOptions options;
  options.patch = patch;
  options.units = "W/(sr m^2)";
  const auto field = codec::CompressedLightField::Encode(dense, options);
  try {
    TableOf(field);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.info().field, "units");
    EXPECT_EQ(e.info().file, "test.wlf");
  }
  AngleGrid grid;
  grid.c_step_deg = 7.0;  // does not divide 90
  EXPECT_THROW(grid.Validate("--angles"), Error);
  grid.c_step_deg = 5.0;
  grid.gamma_step_deg = 0.0;
  EXPECT_THROW(grid.Validate("--angles"), Error);
}

}  // namespace
}  // namespace nfp::photometry
