#include "nfp/photometry/luminaire_files.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <unistd.h>

#include "nfp/core/error.h"
#include "test_fields.h"

namespace nfp::photometry {
namespace {

// A table with no symmetry and values from a closed form.
IntensityTable AsymmetricTable(double c_step = 15.0, double gamma_step = 5.0) {
  IntensityTable t;
  for (double c = 0; c < 360.0 - 1e-9; c += c_step) t.c_deg.push_back(c);
  for (double g = 0; g <= 180.0 + 1e-9; g += gamma_step) t.gamma_deg.push_back(g);
  for (double c : t.c_deg)
    for (double g : t.gamma_deg)
      t.candela.push_back(g < 90 ? 1234.5678 * std::cos(g * M_PI / 180) * (1.3 + std::cos(c * M_PI / 180) +
                                                                           0.2 * std::sin(c * M_PI / 180))
                                 : 0.0);
  return t;
}

LuminaireInfo Info() {
  LuminaireInfo info;
  info.length_m = 0.6;
  info.width_m = 0.3;
  info.flux_lm = 2745.0;
  return info;
}

// Written values have 7 significant digits.
constexpr double kPrintTolerance = 1e-6;

void ExpectSameTable(const IntensityTable& a, const IntensityTable& b) {
  ASSERT_EQ(a.symmetry, b.symmetry);
  ASSERT_EQ(a.c_deg, b.c_deg);
  ASSERT_EQ(a.gamma_deg, b.gamma_deg);
  ASSERT_EQ(a.candela.size(), b.candela.size());
  for (size_t i = 0; i < a.candela.size(); ++i)
    EXPECT_NEAR(a.candela[i], b.candela[i], kPrintTolerance * std::max(1.0, a.MaxCandela())) << i;
}

class RoundTrip : public ::testing::TestWithParam<Symmetry> {};

TEST_P(RoundTrip, IesBothVersionsAndEulumdat) {
  const IntensityTable table = ReduceToSymmetry(AsymmetricTable(), GetParam());
  for (IesVersion version : {IesVersion::k2019, IesVersion::k2002}) {
    const std::string text = WriteIes(table, Info(), version);
    // Every line ends in CR LF and is at most 80 characters.
    std::istringstream lines(text);
    for (std::string line; std::getline(lines, line);) {
      ASSERT_FALSE(line.empty());
      EXPECT_EQ(line.back(), '\r');
      EXPECT_LE(line.size(), 81u);
    }
    const IesFile file = ParseIes(text, "t.ies");
    EXPECT_EQ(file.version, version);
    EXPECT_EQ(file.lumens_per_lamp, -1.0);
    EXPECT_EQ(file.multiplier, 1.0);
    EXPECT_EQ(file.width, 0.3);
    EXPECT_EQ(file.length, 0.6);
    if (version == IesVersion::k2019) {
      EXPECT_EQ(file.file_generation, 1.0001);
    }
    ExpectSameTable(table, file.table);
  }
  const EulumdatFile ldt = ParseEulumdat(WriteEulumdat(table, Info()), "t.ldt");
  EXPECT_EQ(ldt.lamp_sets.at(0).flux_lm, 2745.0);
  EXPECT_EQ(ldt.area_length_mm, 600.0);
  EXPECT_EQ(ldt.area_width_mm, 300.0);
  // cd/klm and back: two roundings of 7 digits.
  ASSERT_EQ(ldt.table.candela.size(), table.candela.size());
  for (size_t i = 0; i < table.candela.size(); ++i)
    EXPECT_NEAR(ldt.table.candela[i], table.candela[i], 2 * kPrintTolerance * table.MaxCandela());
  EXPECT_EQ(ldt.table.c_deg, table.c_deg);
  // All light below the horizon.
  EXPECT_NEAR(ldt.downward_flux_fraction_percent, 100.0, 1e-4);
}

INSTANTIATE_TEST_SUITE_P(Symmetries, RoundTrip,
                         ::testing::Values(Symmetry::kNone, Symmetry::kBilateral, Symmetry::kQuadrilateral,
                                           Symmetry::kRotational),
                         [](const ::testing::TestParamInfo<Symmetry>& param_info) {
                           return std::string(SymmetryName(param_info.param));
                         });

// A file as a third party writes it: LF line ends, a 2002 header with
// [MORE], values spread over lines and commas, a multiplier.
TEST(ParseIes, ReadsOtherWritersLayout) {
  const std::string text =
      "IESNA:LM-63-2002\n[TEST] 123\n[MANUFAC] ACME\n[MORE] lighting\nTILT=NONE\n"
      "1 1000 2 3 1 1 2 0.1 0.1 0\n1.0 1 50\n0 45\n90\n0\n"
      "100, 50\n0\n";
  const IesFile f = ParseIes(text, "x.ies");
  EXPECT_EQ(f.keywords.at(1).second, "ACME\nlighting");
  EXPECT_EQ(f.table.symmetry, Symmetry::kRotational);
  ASSERT_EQ(f.table.candela.size(), 3u);
  EXPECT_EQ(f.table.candela[0], 200.0);
  EXPECT_EQ(f.table.Interpolate(123.0, 22.5), 150.0);
}

struct BadIes {
  const char* name;
  std::string text;
  std::string field;
};

class ParseIesErrors : public ::testing::TestWithParam<BadIes> {};

TEST_P(ParseIesErrors, NameTheLineAndField) {
  try {
    ParseIes(GetParam().text, "bad.ies");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.info().file, "bad.ies");
    EXPECT_GT(e.info().line, 0);
    EXPECT_NE(e.info().field.find(GetParam().field), std::string::npos) << e.what();
  }
}

const std::string kHead = "IESNA:LM-63-2002\n[TEST] 1\nTILT=NONE\n";
INSTANTIATE_TEST_SUITE_P(
    Cases, ParseIesErrors,
    ::testing::Values(
        BadIes{"version", "IESNA91\nTILT=NONE\n", "version"},
        BadIes{"tilt", "IESNA:LM-63-2002\nTILT=INCLUDE\n", "TILT"},
        BadIes{"no_tilt", "IESNA:LM-63-2002\n[TEST] 1\n", "TILT"},
        BadIes{"missing_2019_keywords", "IES:LM-63-2019\n[TEST] 1\nTILT=NONE\n", "TESTLAB"},
        BadIes{"huge_counts", kHead + "1 -1 1 3601 3601 1 2 0 0 0\n1 1 0\n0\n", "number of angles"},
        BadIes{"type_b", kHead + "1 -1 1 2 1 2 2 0 0 0\n1 1 0\n0 90\n0\n1 1\n", "photometric type"},
        BadIes{"descending", kHead + "1 -1 1 2 1 1 2 0 0 0\n1 1 0\n90 0\n0\n1 1\n", "vertical angles"},
        BadIes{"bad_last_horizontal", kHead + "1 -1 1 2 2 1 2 0 0 0\n1 1 0\n0 90\n0 45\n1 1 1 1\n",
               "horizontal angles"},
        BadIes{"negative", kHead + "1 -1 1 2 1 1 2 0 0 0\n1 1 0\n0 90\n0\n1 -1\n", "candela"},
        BadIes{"nan", kHead + "1 -1 1 2 1 1 2 0 0 0\n1 1 0\n0 90\n0\n1 nan\n", "candela"},
        BadIes{"trailing", kHead + "1 -1 1 2 1 1 2 0 0 0\n1 1 0\n0 90\n0\n1 1 7\n", "end of data"},
        BadIes{"short", kHead + "1 -1 1 2 1 1 2 0 0 0\n1 1 0\n0 90\n0\n1\n", "number of angles"}),
    [](const ::testing::TestParamInfo<BadIes>& param_info) { return std::string(param_info.param.name); });

TEST(ParseEulumdat, ErrorsNameTheLineAndField) {
  const std::string good = WriteEulumdat(AsymmetricTable(), Info());
  auto replace_line = [&](int number, const std::string& with) {
    std::istringstream in(good);
    std::string out, line;
    for (int n = 1; std::getline(in, line); ++n) out += (n == number ? with + "\r" : line) + "\n";
    return out;
  };
  const struct {
    int line;
    std::string value, field;
  } cases[] = {{3, "3", "Isym"}, {3, "9", "Isym"}, {4, "999999", "Mc"}, {6, "x", "Ng"}, {29, "-1", "lamp set 1 flux"}};
  for (const auto& c : cases) {
    try {
      ParseEulumdat(replace_line(c.line, c.value), "bad.ldt");
      ADD_FAILURE() << "no error for line " << c.line;
    } catch (const Error& e) {
      EXPECT_EQ(e.info().line, c.line) << e.what();
      EXPECT_NE(e.info().field.find(c.field), std::string::npos) << e.what();
    }
  }
  // Decimal commas, as some European writers use, read as points.
  const EulumdatFile f = ParseEulumdat(replace_line(24, "1,5"), "comma.ldt");
  EXPECT_EQ(f.conversion_factor, 1.5);
}

// Damage sweep: every truncation and 3000 seeded byte damages of a valid
// file of each kind must throw nfp::Error or parse; nothing else.
TEST(LuminaireFiles, DamageSweepThrowsOrParses) {
  const std::string ies = WriteIes(AsymmetricTable(30, 15), Info(), IesVersion::k2019);
  const std::string ldt = WriteEulumdat(AsymmetricTable(30, 15), Info());
  std::mt19937 rng(12);
  for (const std::string* text : {&ies, &ldt}) {
    auto parse = [&](const std::string& s) {
      try {
        if (text == &ies) {
          ParseIes(s, "d.ies");
        } else {
          ParseEulumdat(s, "d.ldt");
        }
      } catch (const Error&) {
      }
    };
    for (size_t n = 0; n < text->size(); n += 7) parse(text->substr(0, n));
    for (int i = 0; i < 3000; ++i) {
      std::string s = *text;
      const int damages = 1 + static_cast<int>(rng() % 4);
      for (int d = 0; d < damages; ++d) s[rng() % s.size()] = static_cast<char>(rng() % 256);
      parse(s);
    }
  }
}

// Inputs the fuzzers found: each must throw or parse.
TEST(LuminaireFiles, Regressions) {
  const std::filesystem::path dir = NFP_PHOTOMETRY_REGRESSIONS_DIR;
  if (!std::filesystem::exists(dir)) return;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    std::ifstream in(entry.path(), std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    try {
      ParseIes(bytes, entry.path().string());
    } catch (const Error&) {
    }
    try {
      ParseEulumdat(bytes, entry.path().string());
    } catch (const Error&) {
    }
  }
}

}  // namespace
}  // namespace nfp::photometry

namespace nfp::photometry {
namespace {

// The standard readers of web rendering (three.js, Babylon.js; pinned in
// tools/ies-check, installed by scripts/setup.sh) load every symmetry of an
// IES file this project writes and build the intensities we expect.
TEST(ExternalReaders, ThreeJsAndBabylonJsLoadOurIesFiles) {
  const std::filesystem::path tool = std::filesystem::path(NFP_SOURCE_DIR) / "tools/ies-check";
  if (!std::filesystem::exists(tool / "node_modules/three") || std::system("node --version > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "node or tools/ies-check/node_modules missing: run scripts/setup.sh";
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("nfp_ies_check_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  for (Symmetry symmetry : {Symmetry::kNone, Symmetry::kBilateral, Symmetry::kQuadrilateral, Symmetry::kRotational}) {
    for (IesVersion version : {IesVersion::k2019, IesVersion::k2002}) {
      const IntensityTable table = ReduceToSymmetry(AsymmetricTable(5, 2.5), symmetry);
      const std::string stem = std::string(SymmetryName(symmetry)) + (version == IesVersion::k2019 ? "_2019" : "_2002");
      const std::filesystem::path ies = dir / (stem + ".ies"), json = dir / (stem + ".json");
      std::ofstream(ies, std::ios::binary) << WriteIes(table, Info(), version);
      // Texel (theta, phi): three.js samples vertical angle phi * 180 / 179,
      // Babylon.js phi itself; both at horizontal angle theta.
      const double peak = table.MaxCandela();
      const int three_columns = symmetry == Symmetry::kRotational ? 1 : 360;
      std::ofstream out(json);
      out.precision(9);
      out << "{\"three\": [";
      for (int theta = 0; theta < three_columns; ++theta) {
        out << (theta ? ",[" : "[");
        for (int phi = 0; phi < 180; ++phi) out << (phi ? "," : "") << table.Interpolate(theta, phi * 180.0 / 179.0) / peak;
        out << "]";
      }
      // Babylon.js writes a symmetric file's texels at the folded angle
      // only (its loader indexes by the mirrored angle), so the stored C
      // range is what it fills.
      const int babylon_columns = symmetry == Symmetry::kBilateral       ? 181
                                  : symmetry == Symmetry::kQuadrilateral ? 91
                                                                         : 360;
      out << "], \"babylon\": [";
      for (int theta = 0; theta < babylon_columns; ++theta) {
        out << (theta ? ",[" : "[");
        for (int phi = 0; phi < 180; ++phi) out << (phi ? "," : "") << table.Interpolate(theta, phi) / peak;
        out << "]";
      }
      out << "]}\n";
      out.close();
      const std::string command = "node " + (tool / "check.mjs").string() + " " + ies.string() + " " + json.string();
      EXPECT_EQ(std::system(command.c_str()), 0) << command;
    }
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace nfp::photometry
