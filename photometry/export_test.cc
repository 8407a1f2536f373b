#include "nfp/photometry/export.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <unistd.h>

#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "test_fields.h"

namespace nfp::photometry {
namespace {

using testing::TempDir;

TEST(ExportLuminaire, WritesBothFilesWithTheFluxOfTheWlf) {
  const auto dir = TempDir("nfp_export_");
  const Patch patch = testing::OpeningPatch();
  // Brighter along +x: bilateral about the C0-C180 plane, nothing more.
  const auto field = testing::EncodeField(MakeGridShape(4, 4, 32, 32), patch, [](double, double, double mx, double) {
    return 1000.0 * (1.0 + 0.5 * mx);
  });
  ExportOptions options;
  options.ies_path = dir / "a.ies";
  options.ldt_path = dir / "a.ldt";
  const ExportSummary s = ExportLuminaire({&field}, {"a.wlf"}, options);
  EXPECT_EQ(s.table.symmetry, Symmetry::kBilateral);
  ASSERT_EQ(s.written.size(), 2u);
  // The table against the .wlf: within a few times the grid's own
  // quadrature estimate (|table - table at half steps|; measured 0.19 %
  // and +0.08 % on this field), which the rim's bilinear blend dominates.
  const double quadrature = std::abs(s.table_flux_lm - s.fine_table_flux_lm);
  EXPECT_LT(quadrature, 0.005 * s.wlf_flux_lm);
  EXPECT_NEAR(s.table_flux_lm, s.wlf_flux_lm, 2 * quadrature);
  const IesFile ies = ParseIes(ReadFile(options.ies_path, 1 << 20), "a.ies");
  EXPECT_EQ(ies.table.symmetry, Symmetry::kBilateral);
  EXPECT_NEAR(ies.length, 0.6, 1e-12);
  EXPECT_NEAR(ies.width, 0.3, 1e-12);
  EXPECT_NEAR(TableFlux(ies.table), s.table_flux_lm, 1e-5 * s.table_flux_lm);
  const EulumdatFile ldt = ParseEulumdat(ReadFile(options.ldt_path, 1 << 20), "a.ldt");
  EXPECT_EQ(ldt.symmetry_indicator, 2);
  EXPECT_NEAR(TableFlux(ldt.table), s.table_flux_lm, 1e-5 * s.table_flux_lm);
  std::filesystem::remove_all(dir);
}

TEST(ExportLuminaire, BadInputWritesNothing) {
  const auto dir = TempDir("nfp_export_bad_");
  LightField dense(MakeGridShape(2, 2, 4, 4), 1);
  dense.at(0, 0, 1, 1) = 1.0f;
  codec::EncodeOptions encode;
  encode.units = "";  // no photometric units
  const auto field = codec::CompressedLightField::Encode(dense, encode);
  ExportOptions options;
  options.ies_path = dir / "b.ies";
  options.ldt_path = dir / "b.ldt";
  try {
    ExportLuminaire({&field}, {"b.wlf"}, options);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.info().file, "b.wlf");
    EXPECT_EQ(e.info().field, "units");
  }
  options.angles.gamma_step_deg = 7.0;  // does not divide 180
  try {
    ExportLuminaire({&field}, {"b.wlf"}, options);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.info().field, "--angles");
  }
  EXPECT_FALSE(std::filesystem::exists(options.ies_path));
  EXPECT_FALSE(std::filesystem::exists(options.ldt_path));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace nfp::photometry
