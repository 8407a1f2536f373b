// The Zemax binary source file beside the TM-25 file, the far field binned
// from rays, and the independent Python reader (tests/ray_file_check.py).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <unistd.h>

#include "nfp/core/error.h"
#include "nfp/photometry/rays.h"
#include "nfp/photometry/tm25.h"
#include "nfp/photometry/zemax_source.h"
#include "test_fields.h"

namespace nfp::photometry {
namespace {

constexpr double kPi = std::numbers::pi;

using testing::ChiSquareLimit;
using testing::TempDir;

template <typename Reader>
std::vector<float> ReadAll(Reader& reader) {
  return testing::ReadAllRays(reader, kRaysPerChunk);
}

TEST(ZemaxRayFile, HoldsTheTm25FilesRays) {
  const auto dir = TempDir("nfp_zemax_same_");
  const auto field = testing::EncodeField(MakeGridShape(4, 4, 8, 8), testing::OpeningPatch(), testing::SmoothRadiance);
  const codec::CompressedLightField* patches[] = {&field};
  const std::string names[] = {"same.wlf"};
  RayExportOptions options;
  options.path = dir / "same.ray";
  options.zemax_path = dir / "same.dat";
  options.rays = 2 * kRaysPerChunk + 5;
  options.seed = 9;
  options.threads = 2;
  const RayExportSummary s = ExportRayFile(patches, names, options);
  EXPECT_EQ(s.zemax_file_bytes, 208 + options.rays * 28);
  EXPECT_EQ(std::filesystem::file_size(options.zemax_path), s.zemax_file_bytes);
  Tm25Reader tm25(options.path);
  ZemaxSourceReader zemax(options.zemax_path);
  const ZemaxSourceHeader& z = zemax.header();
  EXPECT_EQ(z.rays, options.rays);
  EXPECT_EQ(z.flux_type, ZemaxSourceHeader::FluxType::kLumens);
  EXPECT_EQ(z.units, ZemaxSourceHeader::Units::kMillimetres);
  EXPECT_EQ(z.format, ZemaxSourceHeader::Format::kFluxOnly);
  EXPECT_EQ(z.ray_set_flux, tm25.header().luminous_flux_lm);
  EXPECT_EQ(z.source_flux, tm25.header().luminous_flux_lm);
  EXPECT_NE(z.description.find("seed 9"), std::string::npos) << z.description;
  const std::vector<float> a = ReadAll(tm25), b = ReadAll(zemax);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a, b);  // bit for bit: the same rays in the same order
  // Binned illuminance reads both formats alike.
  ReceiverPlane plane;
  plane.origin = {-0.6, -0.6, -0.6};
  plane.width_m = plane.height_m = 1.2;
  plane.nx = plane.ny = 4;
  EXPECT_EQ(RayFileIlluminance(options.path, plane), RayFileIlluminance(options.zemax_path, plane));
  std::filesystem::remove_all(dir);
}

// The far field of a Lambertian opening's rays: the rays in each C-gamma
// cell against the closed form's share of the flux there, by chi-square
// (a Lambertian field's flux in gamma0..gamma1, C0..C1 is
// L A (C1 - C0) (sin^2 gamma1 - sin^2 gamma0) / 2; the rays of a uniform
// field are exactly Lambertian, docs/photometry.md).
TEST(RayFileIntensity, LambertianRaysFillTheCellsAsTheCosineLaw) {
  const auto dir = TempDir("nfp_rays_far_");
  const auto field = testing::EncodeField(MakeGridShape(2, 2, 32, 32), testing::OpeningPatch(),
                                          [](double, double, double, double) { return 1000.0; });
  const codec::CompressedLightField* patches[] = {&field};
  const std::string names[] = {"far.wlf"};
  RayExportOptions options;
  options.zemax_path = dir / "far.dat";
  options.rays = 1'000'000;
  const RayExportSummary s = ExportRayFile(patches, names, options);
  AngleGrid grid;
  grid.c_step_deg = 10;
  grid.gamma_step_deg = 5;
  const IntensityTable table = RayFileIntensity(options.zemax_path, grid, PhotometricFrame{});
  ASSERT_EQ(table.c_deg.size(), 36u);
  ASSERT_EQ(table.gamma_deg.size(), 37u);
  const double ray_flux = s.ray_flux_lm / static_cast<double>(options.rays), n = static_cast<double>(options.rays);
  const double deg = kPi / 180, half = 2.5 * deg, dc = 10 * deg;
  double chi2 = 0.0, total = 0.0, above = 0.0;
  int cells = 0;
  for (size_t g = 0; g < table.gamma_deg.size(); ++g) {
    const double gamma = table.gamma_deg[g] * deg;
    const bool cap = g == 0 || g + 1 == table.gamma_deg.size();
    const double lo = std::max(0.0, gamma - half), hi = std::min(kPi / 2, gamma + half);
    const double sin2 = std::pow(std::sin(hi), 2) - std::pow(std::sin(lo), 2);
    const double share = hi <= lo ? 0.0 : cap ? sin2 : dc * sin2 / (2 * kPi);
    const double solid = cap ? 2 * kPi * (1 - std::cos(half)) : dc * (std::cos(gamma - half) - std::cos(gamma + half));
    for (size_t c = 0; c < (cap ? 1 : table.c_deg.size()); ++c) {
      const double rays = table.at(c, g) * solid / ray_flux;
      total += rays;
      if (share == 0.0) {
        above += rays;
        continue;
      }
      chi2 += std::pow(rays - n * share, 2) / (n * share);
      ++cells;
    }
    if (cap) {
      for (size_t c = 1; c < table.c_deg.size(); ++c) EXPECT_EQ(table.at(c, g), table.at(0, g)) << "the cap is shared";
    }
  }
  RecordProperty("chi2", std::to_string(chi2) + " over " + std::to_string(cells) + " cells");
  EXPECT_NEAR(total, n, 1e-6 * n);  // every ray lands in one cell
  EXPECT_EQ(above, 0.0);            // none above the opening's plane
  EXPECT_LT(chi2, ChiSquareLimit(cells - 1.0)) << cells << " cells";
  std::filesystem::remove_all(dir);
}

// Each ray lands in the cell of its own (C, gamma), turned the photometric
// frame's way (C90 = c0 x nadir): rays at chosen angles, one each.
TEST(RayFileIntensity, PutsEachRayInTheCellOfItsDirection) {
  const auto dir = TempDir("nfp_rays_cells_");
  const PhotometricFrame frame;
  struct Ray {
    double c, gamma;    // the ray's direction
    size_t ci, gi;      // the cell it must land in (5 and 2.5 degree steps)
  };
  const Ray cases[] = {{30, 40, 6, 16}, {96, 90, 19, 36}, {270, 121, 54, 48}, {358, 60, 0, 24}, {200, 1, 0, 0}};
  ZemaxSourceHeader h;
  h.rays = std::size(cases);
  h.source_flux = h.ray_set_flux = static_cast<float>(h.rays);
  std::string bytes = WriteZemaxSourceHeader(h);
  for (const Ray& r : cases) {
    const Eigen::Vector3d d = frame.Direction(r.c, r.gamma);
    const float ray[7] = {0, 0, 0, static_cast<float>(d.x()), static_cast<float>(d.y()), static_cast<float>(d.z()), 1.0f};
    bytes.append(reinterpret_cast<const char*>(ray), sizeof ray);
  }
  std::ofstream(dir / "cells.dat", std::ios::binary) << bytes;
  const IntensityTable table = RayFileIntensity(dir / "cells.dat", AngleGrid{}, frame);
  const double deg = kPi / 180, half = 1.25 * deg, dc = 5 * deg;
  double found = 0.0;
  for (const Ray& r : cases) {
    const double gamma = table.gamma_deg[r.gi] * deg;
    const double solid = r.gi == 0 ? 2 * kPi * (1 - std::cos(half)) : dc * (std::cos(gamma - half) - std::cos(gamma + half));
    EXPECT_NEAR(table.at(r.ci, r.gi) * solid, 1.0, 1e-6) << r.c << " " << r.gamma;
  }
  for (size_t c = 0; c < table.c_deg.size(); ++c)
    for (size_t g = 1; g < table.gamma_deg.size(); ++g) found += table.at(c, g) > 0;
  EXPECT_EQ(found, std::size(cases) - 1.0);  // nothing else lit (the cap aside)
  std::filesystem::remove_all(dir);
}

TEST(LuminousRayReader, ConvertsUnitsAndRefusesRaysWithoutLumens) {
  const auto dir = TempDir("nfp_rays_reader_");
  ZemaxSourceHeader h;
  h.rays = 1;
  h.units = ZemaxSourceHeader::Units::kMetres;
  h.source_flux = h.ray_set_flux = 2.0f;
  const float ray[7] = {0.25f, -0.5f, 1.0f, 0.0f, 0.0f, -1.0f, 2.0f};
  std::string bytes = WriteZemaxSourceHeader(h) + std::string(reinterpret_cast<const char*>(ray), sizeof ray);
  std::ofstream(dir / "metres.dat", std::ios::binary) << bytes;
  LuminousRayReader metres(dir / "metres.dat");
  EXPECT_STREQ(metres.format(), "Zemax");
  std::vector<float> rays;
  ASSERT_EQ(metres.Read(10, &rays), 1u);
  EXPECT_EQ(rays, (std::vector<float>{250.0f, -500.0f, 1000.0f, 0.0f, 0.0f, -1.0f, 2.0f}));
  h.units = ZemaxSourceHeader::Units::kMillimetres;
  h.flux_type = ZemaxSourceHeader::FluxType::kWatts;
  std::ofstream(dir / "watts.dat", std::ios::binary)
      << WriteZemaxSourceHeader(h) + std::string(reinterpret_cast<const char*>(ray), sizeof ray);
  std::ofstream(dir / "text.dat", std::ios::binary) << "x y z l m n flux\n0 0 0 0 0 1 1\n";
  Tm25Header radiant;  // a TM-25 file in watts only
  radiant.rays = 1;
  radiant.radiant_flux = true;
  radiant.luminous_flux = false;
  std::ofstream(dir / "watts.ray", std::ios::binary)
      << WriteTm25Header(radiant) + std::string(reinterpret_cast<const char*>(ray), sizeof ray);
  auto field_of = [](const std::filesystem::path& path) {
    try {
      LuminousRayReader reader(path);
    } catch (const Error& e) {
      EXPECT_EQ(e.info().file, path.string());
      return e.info().field;
    }
    return std::string("no error");
  };
  EXPECT_EQ(field_of(dir / "watts.dat"), "flux type");
  EXPECT_EQ(field_of(dir / "watts.ray"), "luminous flux flag");
  EXPECT_EQ(field_of(dir / "text.dat"), "file type");
  EXPECT_EQ(field_of(dir / "missing.dat"), "");
  std::filesystem::remove_all(dir);
}

TEST(ZemaxRayFile, BadOptionsNameTheOptionAndWriteNothing) {
  const auto dir = TempDir("nfp_zemax_bad_");
  const auto field = testing::EncodeField(MakeGridShape(2, 2, 4, 4), testing::OpeningPatch(), testing::SmoothRadiance);
  const codec::CompressedLightField* patches[] = {&field};
  const std::string names[] = {"b.wlf"};
  auto field_of = [&](const RayExportOptions& o) {
    try {
      ExportRayFile(patches, names, o);
    } catch (const Error& e) {
      return e.info().field;
    }
    return std::string("no error");
  };
  RayExportOptions none;
  EXPECT_EQ(field_of(none), "--tm25/--zemax-ray");
  RayExportOptions same;
  same.path = same.zemax_path = dir / "b.ray";
  EXPECT_EQ(field_of(same), "--zemax-ray");
  RayExportOptions many;
  many.zemax_path = dir / "b.dat";
  many.rays = kMaxRays + 1;
  EXPECT_EQ(field_of(many), "--rays");
  EXPECT_TRUE(std::filesystem::is_empty(dir));
  std::filesystem::remove_all(dir);
}

// Runs tests/ray_file_check.py (Python, written from the published layouts,
// not from this reader) and returns its JSON, or null if it failed.
nlohmann::json RunChecker(const std::string& arguments) {
  const std::string command =
      "python3 " + (std::filesystem::path(NFP_SOURCE_DIR) / "tests/ray_file_check.py").string() + " " + arguments;
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(::popen(command.c_str(), "r"), ::pclose);
  if (!pipe) return nullptr;
  std::string out;
  char buffer[4096];
  while (const size_t n = std::fread(buffer, 1, sizeof buffer, pipe.get())) out.append(buffer, n);
  if (::pclose(pipe.release()) != 0) return nullptr;
  return nlohmann::json::parse(out, nullptr, false);
}

// The independent reader loads what ExportRayFile writes, in both formats,
// mono and RGB (tristimulus columns), checks every field its layout knows
// (see its docstring), and reads every column to the same sums as this
// project's readers: the two agree on where each value lies.
TEST(IndependentReader, PythonReaderLoadsBothFormatsAndAgreesOnEveryColumn) {
  if (std::system("python3 --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "python3 missing";
  const auto dir = TempDir("nfp_rays_python_");
  LightField rgb(MakeGridShape(2, 2, 8, 8), 3);
  for (int c = 0; c < 3; ++c)
    for (float& value : rgb.channel(c)) value = 200.0f + 150.0f * static_cast<float>(c);
  codec::EncodeOptions encode;
  encode.patch = testing::OpeningPatch();
  encode.units = "cd/m^2";
  const auto rgb_field = codec::CompressedLightField::Encode(rgb, encode);
  const auto mono_field = testing::EncodeField(MakeGridShape(4, 4, 8, 8), testing::OpeningPatch(), testing::SmoothRadiance);
  for (const auto* field : {&mono_field, &rgb_field}) {
    const codec::CompressedLightField* patches[] = {field};
    const std::string names[] = {"p.wlf"};
    RayExportOptions options;
    options.path = dir / "p.ray";
    options.zemax_path = dir / "p.dat";
    options.rays = 20'000;
    ExportRayFile(patches, names, options);
    Tm25Reader tm25(options.path);
    ZemaxSourceReader zemax(options.zemax_path);
    const int columns = tm25.header().columns();
    EXPECT_EQ(columns, field == &rgb_field ? 9 : 7);
    const std::vector<float> rays = ReadAll(tm25);
    std::vector<double> sums(columns, 0.0), squares(columns, 0.0);
    for (size_t r = 0; r < rays.size() / columns; ++r)
      for (int i = 0; i < columns; ++i) {
        sums[i] += rays[r * columns + i];
        squares[i] += double(rays[r * columns + i]) * rays[r * columns + i];
      }
    for (const auto& [path, n] : {std::pair{options.path, columns}, std::pair{options.zemax_path, 7}}) {
      const nlohmann::json j = RunChecker("summary " + path.string());
      ASSERT_FALSE(j.is_null() || j.is_discarded()) << path;
      EXPECT_EQ(j["format"], path == options.path ? "TM-25" : "Zemax");
      EXPECT_EQ(j["rays"], options.rays);
      EXPECT_EQ(j["columns"], n);
      ASSERT_EQ(j["column_sums"].size(), static_cast<size_t>(n));
      // Both sum the same floats in double in the same order: equal but for
      // the printed digits (Python prints 17 significant digits).
      for (int i = 0; i < n; ++i) {
        EXPECT_NEAR(j["column_sums"][i].get<double>(), sums[i], 1e-12 * (std::abs(sums[i]) + 1)) << path << " " << i;
        EXPECT_NEAR(j["column_squares"][i].get<double>(), squares[i], 1e-12 * squares[i] + 1e-300) << path << " " << i;
      }
      if (path == options.path) {
        EXPECT_EQ(j["texts"][3], "nfp export --tm25");
        EXPECT_EQ(j["flags"][6], field == &rgb_field ? 1 : 0);  // tristimulus
      }
    }
    const nlohmann::json same = RunChecker("same-rays " + options.path.string() + " " + options.zemax_path.string());
    ASSERT_FALSE(same.is_null() || same.is_discarded());
    EXPECT_TRUE(same["same"].get<bool>());
  }
  // And it refuses a damaged file: one ray's direction no longer unit.
  {
    std::string bytes;
    {
      std::ifstream in(dir / "p.dat", std::ios::binary);
      bytes.assign(std::istreambuf_iterator<char>(in), {});
    }
    const float bad = 0.5f;
    std::memcpy(bytes.data() + 208 + 5 * 28 + 20, &bad, 4);  // ray 5's n
    std::ofstream(dir / "bad.dat", std::ios::binary) << bytes;
    EXPECT_TRUE(RunChecker("summary " + (dir / "bad.dat").string()).is_null());
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace nfp::photometry
