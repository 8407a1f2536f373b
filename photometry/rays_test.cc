#include "nfp/photometry/rays.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <unistd.h>

#include "nfp/codec/photometry.h"
#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/photometry/tm25.h"
#include "test_fields.h"

namespace nfp::photometry {
namespace {

using testing::ChiSquare;
using testing::ChiSquareLimit;
using testing::TempDir;

// Reads every ray of a file.
std::vector<float> ReadAll(const std::filesystem::path& path, Tm25Header* header) {
  Tm25Reader reader(path);
  *header = reader.header();
  return testing::ReadAllRays(reader, kRaysPerChunk);
}

TEST(RayFile, RayHistogramMatchesTheCellsFlux) {
  const auto dir = TempDir("nfp_rays_chi2_");
  const Patch patch = testing::OpeningPatch();
  const auto field = testing::EncodeField(MakeGridShape(4, 4, 8, 8), patch, testing::SmoothRadiance);
  const codec::CompressedLightField* patches[] = {&field};
  const std::string names[] = {"chi2.wlf"};
  RayExportOptions options;
  options.path = dir / "chi2.ray";
  options.rays = 600'000;
  const RayExportSummary s = ExportRayFile(patches, names, options);
  Tm25Header h;
  const std::vector<float> rays = ReadAll(options.path, &h);
  const RaySampler sampler(patches, names);
  std::vector<double> observed(sampler.cells(), 0.0), expected(sampler.cells());
  for (size_t i = 0; i < sampler.cells(); ++i) expected[i] = static_cast<double>(options.rays) * sampler.cell_flux_lm(i) / sampler.flux_lm();
  for (uint64_t r = 0; r < h.rays; ++r) {
    const float* ray = &rays[r * h.columns()];
    const int64_t cell = sampler.CellOf(0, Eigen::Vector3d(ray[0], ray[1], ray[2]) / 1000.0,
                                        Eigen::Vector3d(ray[3], ray[4], ray[5]));
    ASSERT_GE(cell, 0) << "ray " << r << " outside the patch's cells";
    ASSERT_GT(sampler.cell_flux_lm(cell), 0.0) << "ray " << r << " in a cell with no flux";
    observed[cell] += 1.0;
  }
  const auto [chi2, dof] = ChiSquare(observed, expected);
  EXPECT_GT(dof, 500);  // most of the 1024 cells are inside the disk
  EXPECT_LT(chi2, ChiSquareLimit(dof)) << "dof " << dof;
  EXPECT_GT(s.ray_flux_lm, 0.0);
  std::filesystem::remove_all(dir);
}

// Against closed forms, not the cells: a Lambertian opening emits with
// sin^2(theta) uniform on [0, 1) (the flux within theta is sin^2 theta of
// the total) and positions uniform over the opening. This checks the
// sampling inside each cell, the rim's cells included.
TEST(RayFile, LambertianRaysFollowTheCosineLawAndFillTheOpening) {
  const auto dir = TempDir("nfp_rays_lambert_");
  const Patch patch = testing::OpeningPatch();
  const auto field = testing::EncodeField(MakeGridShape(2, 2, 16, 16), patch, [](double, double, double, double) {
    return 1000.0;
  });
  const codec::CompressedLightField* patches[] = {&field};
  const std::string names[] = {"lambert.wlf"};
  RayExportOptions options;
  options.path = dir / "lambert.ray";
  options.rays = 200'000;
  ExportRayFile(patches, names, options);
  Tm25Header h;
  const std::vector<float> rays = ReadAll(options.path, &h);
  constexpr int kBins = 40;
  std::vector<double> sin2(kBins, 0.0), azimuth(kBins, 0.0), position(kBins * kBins, 0.0);
  for (uint64_t r = 0; r < h.rays; ++r) {
    const float* ray = &rays[r * h.columns()];
    const Eigen::Vector3d d(ray[3], ray[4], ray[5]);
    const double cos_theta = d.dot(patch.normal);
    ASSERT_GT(cos_theta, 0.0);
    sin2[std::min(kBins - 1, static_cast<int>((1.0 - cos_theta * cos_theta) * kBins))] += 1;
    const double phi = std::atan2(d.dot(patch.bitangent()), d.dot(patch.tangent)) + std::numbers::pi;
    azimuth[std::min(kBins - 1, static_cast<int>(phi / (2 * std::numbers::pi) * kBins))] += 1;
    const Eigen::Vector3d p = Eigen::Vector3d(ray[0], ray[1], ray[2]) / 1000.0 - patch.origin;
    const int i = std::clamp(static_cast<int>(p.dot(patch.tangent) / patch.width_m * kBins), 0, kBins - 1);
    const int j = std::clamp(static_cast<int>(p.dot(patch.bitangent()) / patch.height_m * kBins), 0, kBins - 1);
    position[j * kBins + i] += 1;
  }
  for (const auto* histogram : {&sin2, &azimuth, &position}) {
    const std::vector<double> expected(histogram->size(), double(h.rays) / static_cast<double>(histogram->size()));
    const auto [chi2, dof] = ChiSquare(*histogram, expected);
    EXPECT_LT(chi2, ChiSquareLimit(dof)) << "dof " << dof;
  }
  std::filesystem::remove_all(dir);
}

TEST(RayFile, FluxSumAndDeclaredCountsAndSizes) {
  const auto dir = TempDir("nfp_rays_flux_");
  const auto field = testing::EncodeField(MakeGridShape(4, 4, 8, 8), testing::OpeningPatch(), testing::SmoothRadiance);
  const codec::CompressedLightField* patches[] = {&field};
  const std::string names[] = {"flux.wlf"};
  RayExportOptions options;
  options.path = dir / "flux.ray";
  options.rays = 3 * kRaysPerChunk + 17;  // a partial last chunk
  const RayExportSummary s = ExportRayFile(patches, names, options);
  EXPECT_EQ(s.rays, options.rays);
  EXPECT_EQ(std::filesystem::file_size(options.path), 36288 + options.rays * 28);
  EXPECT_EQ(s.file_bytes, std::filesystem::file_size(options.path));
  Tm25Header h;
  const std::vector<float> rays = ReadAll(options.path, &h);
  EXPECT_EQ(h.rays, options.rays);
  EXPECT_EQ(rays.size(), options.rays * 7);
  EXPECT_FALSE(h.tristimulus);
  double sum = 0.0;
  for (uint64_t r = 0; r < h.rays; ++r) {
    EXPECT_EQ(rays[r * 7 + 6], rays[6]) << "every ray carries the same flux";
    sum += rays[r * 7 + 6];
  }
  // The rays' sum is the header's total to float rounding of the total (6e-8).
  EXPECT_NEAR(sum, h.luminous_flux_lm, 1e-7 * sum);
  EXPECT_NEAR(sum, s.ray_flux_lm, 1e-9 * sum);
  // A lossless, non-negative field: the rays carry all of the .wlf's flux
  // (the root coefficient's 4 W H mean(L)) to the float sums of the encoder.
  // What is dropped is the float round trip's residue in the zero cells
  // outside the disk (about 1e-7 cd/m^2 each).
  EXPECT_LT(s.dropped_lm, 1e-8 * s.ray_flux_lm);
  EXPECT_NEAR(s.ray_flux_lm, codec::TotalFlux(field).luminous_lm, 1e-6 * s.ray_flux_lm);
  std::filesystem::remove_all(dir);
}

TEST(RayFile, SameRaysForASeedWhateverTheThreadCount) {
  const auto dir = TempDir("nfp_rays_seed_");
  const auto field = testing::EncodeField(MakeGridShape(4, 4, 8, 8), testing::OpeningPatch(), testing::SmoothRadiance);
  const codec::CompressedLightField* patches[] = {&field};
  const std::string names[] = {"seed.wlf"};
  RayExportOptions options;
  options.rays = 5 * kRaysPerChunk + 3;
  options.created = "2026-12-16T00:00:00Z";
  options.path = dir / "one.ray";
  options.threads = 1;
  ExportRayFile(patches, names, options);
  options.path = dir / "three.ray";
  options.threads = 3;
  ExportRayFile(patches, names, options);
  options.path = dir / "other_seed.ray";
  options.seed = 2;
  ExportRayFile(patches, names, options);
  const uint64_t limit = uint64_t{1} << 30;
  EXPECT_EQ(ReadFile(dir / "one.ray", limit), ReadFile(dir / "three.ray", limit));
  const std::string a = ReadFile(dir / "one.ray", limit), b = ReadFile(dir / "other_seed.ray", limit);
  EXPECT_EQ(a.substr(0, 36288 - 8000), b.substr(0, 36288 - 8000));  // header up to the seed's text
  EXPECT_NE(a.substr(36288), b.substr(36288));
  std::filesystem::remove_all(dir);
}

// An RGB field of a grey (R = G = B) opening: each ray's X / Y and Z / Y
// are those of the D65 white point, x = 0.3127, y = 0.3290 (CIE 15), so
// X / Y = x / y and Z / Y = (1 - x - y) / y.
TEST(RayFile, RgbFieldsCarryTristimulusValues) {
  const auto dir = TempDir("nfp_rays_rgb_");
  LightField dense(MakeGridShape(2, 2, 8, 8), 3);
  for (int c = 0; c < 3; ++c)
    for (float& value : dense.channel(c)) value = 500.0f;
  codec::EncodeOptions encode;
  encode.patch = testing::OpeningPatch();
  encode.units = "cd/m^2";
  const auto field = codec::CompressedLightField::Encode(dense, encode);
  const codec::CompressedLightField* patches[] = {&field};
  const std::string names[] = {"rgb.wlf"};
  RayExportOptions options;
  options.path = dir / "rgb.ray";
  options.rays = 1000;
  const RayExportSummary s = ExportRayFile(patches, names, options);
  EXPECT_TRUE(s.tristimulus);
  Tm25Header h;
  const std::vector<float> rays = ReadAll(options.path, &h);
  ASSERT_TRUE(h.tristimulus);
  ASSERT_EQ(h.columns(), 9);
  EXPECT_EQ(std::filesystem::file_size(options.path), 36288u + 1000 * 36);
  // x and y are given to 4 decimals (+-5e-5): that moves X / Y by up to
  // 2e-4 and Z / Y by up to 5e-4 ((dx + (1 + Z/Y) dy) / y).
  constexpr double kWhiteTolerance = 5e-4;
  const double x = 0.3127, y = 0.3290;
  for (int r = 0; r < 1000; r += 97) {
    const float* ray = &rays[r * 9];
    EXPECT_NEAR(ray[7] / ray[6], x / y, kWhiteTolerance);
    EXPECT_NEAR(ray[8] / ray[6], (1 - x - y) / y, kWhiteTolerance);
  }
  std::filesystem::remove_all(dir);
}

// Illuminance by binning the rays of a Lambertian opening against the
// closed form (Howell's configuration factor, as in illuminance_test)
// averaged over each receiver cell: the binned value is that average, so
// what is left is the rays' noise.
double CornerIlluminance(double luminance, double a, double b, double h) {
  const double x = a / h, y = b / h;
  return luminance / 2 *
         (x / std::sqrt(1 + x * x) * std::atan(y / std::sqrt(1 + x * x)) +
          y / std::sqrt(1 + y * y) * std::atan(x / std::sqrt(1 + y * y)));
}
double OpeningIlluminance(double luminance, double x, double y, double h) {  // opening [-0.3, 0.3] x [-0.15, 0.15]
  double e = 0.0;
  for (double a : {x + 0.3, 0.3 - x})
    for (double b : {y + 0.15, 0.15 - y}) e += std::copysign(1.0, a) * std::copysign(1.0, b) *
                                                 CornerIlluminance(luminance, std::abs(a), std::abs(b), h);
  return e;
}

TEST(RayFile, BinnedIlluminanceMatchesTheClosedForm) {
  const auto dir = TempDir("nfp_rays_lux_");
  constexpr double kLuminance = 1000.0;
  const auto field = testing::EncodeField(MakeGridShape(2, 2, 32, 32), testing::OpeningPatch(),
                                          [](double, double, double, double) { return kLuminance; });
  const codec::CompressedLightField* patches[] = {&field};
  const std::string names[] = {"lux.wlf"};
  RayExportOptions options;
  options.path = dir / "lux.ray";
  options.rays = 1'000'000;
  const RayExportSummary s = ExportRayFile(patches, names, options);
  ReceiverPlane plane;  // 0.6 m below the opening, facing it
  plane.origin = {-0.6, -0.6, -0.6};
  plane.width_m = plane.height_m = 1.2;
  plane.nx = plane.ny = 4;
  const std::vector<double> binned = RayFileIlluminance(options.path, plane);
  const double cell_area = 0.3 * 0.3, ray_flux = s.ray_flux_lm / static_cast<double>(options.rays);
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) {
      double mean = 0.0;  // 32^2 midpoints of the cell: the closed form is smooth there
      for (int b = 0; b < 32; ++b)
        for (int a = 0; a < 32; ++a)
          mean += OpeningIlluminance(kLuminance, -0.6 + 0.3 * (i + (a + 0.5) / 32), -0.6 + 0.3 * (j + (b + 0.5) / 32),
                                     0.6) / 1024;
      // Rays in the cell are binomial: 4 standard deviations of the count.
      const double rays_in_cell = mean * cell_area / ray_flux;
      const double tolerance = 4.0 / std::sqrt(rays_in_cell);
      EXPECT_NEAR(binned[j * 4 + i] / mean, 1.0, tolerance) << i << "," << j << " rays " << rays_in_cell;
    }
  std::filesystem::remove_all(dir);
}

TEST(RayFile, BadInputNamesTheOptionAndWritesNothing) {
  const auto dir = TempDir("nfp_rays_bad_");
  LightField dense(MakeGridShape(2, 2, 4, 4), 1);
  dense.at(0, 0, 1, 1) = 1.0f;
  codec::EncodeOptions encode;
  encode.units = "";
  const auto no_units = codec::CompressedLightField::Encode(dense, encode);
  const codec::CompressedLightField* patches[] = {&no_units};
  const std::string names[] = {"b.wlf"};
  RayExportOptions options;
  options.path = dir / "b.ray";
  auto field_of = [&](const RayExportOptions& o) {
    try {
      ExportRayFile(patches, names, o);
    } catch (const Error& e) {
      return e.info().field;
    }
    return std::string("no error");
  };
  EXPECT_EQ(field_of(options), "units");
  for (uint64_t rays : {uint64_t{0}, kMaxRays + 1}) {
    RayExportOptions o = options;
    o.rays = rays;
    EXPECT_EQ(field_of(o), "--rays");
  }
  EXPECT_FALSE(std::filesystem::exists(options.path));
  EXPECT_TRUE(std::filesystem::is_empty(dir));  // no temporary left either
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace nfp::photometry
