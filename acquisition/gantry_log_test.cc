#include "nfp/acquisition/gantry_log.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "gantry_log_fuzz.h"
#include "nfp/core/error.h"
#include "nfp/core/file_io.h"

namespace nfp::acquisition {
namespace {

namespace fs = std::filesystem;

ErrorInfo ErrorOf(const std::string& text) {
  try {
    ParseGantryLogCsv(text, "log.csv");
  } catch (const Error& e) {
    return e.info();
  }
  ADD_FAILURE() << "accepted:\n" << text;
  return {};
}

TEST(GantryLog, ColumnsInAnyCaseAndOrder) {
  const GantryLog log = ParseGantryLogCsv(
      "# comment\n\nExposure_S , FILE,kind,ELEVATION_DEG,azimuth_deg,Position,Gain\n"
      "0.15, b.png, Target, -22.5, 60, 3, 2\n0.004,l.png,luminance,-22.5,60,3,2\n",
      "log.csv");
  ASSERT_EQ(log.rows.size(), 2u);
  EXPECT_EQ(log.rows[0].line, 4);
  EXPECT_EQ(log.rows[0].file, "b.png");
  EXPECT_EQ(log.rows[0].kind, LogFrameKind::kTarget);
  EXPECT_EQ(log.rows[0].elevation_deg, -22.5);
  EXPECT_EQ(log.rows[0].azimuth_deg, 60);
  EXPECT_EQ(log.rows[0].exposure_s, 0.15);
  EXPECT_EQ(log.rows[0].position, 3);
  EXPECT_TRUE(log.rows[0].has_gain);
  EXPECT_EQ(log.rows[1].kind, LogFrameKind::kLuminance);
  EXPECT_EQ(log.rows[1].exposure_s, 0.004);
}

TEST(GantryLog, DarkRowsAndUnknownKinds) {
  const GantryLog log = ParseGantryLogCsv("file,kind,azimuth_deg,elevation_deg,exposure_s\nd.png,DARK,0,0,0.032\n", "log.csv");
  ASSERT_EQ(log.rows.size(), 1u);
  EXPECT_EQ(log.rows[0].kind, LogFrameKind::kDark);
  const ErrorInfo e = ErrorOf("file,kind,azimuth_deg,elevation_deg,exposure_s\nf.png,flatfield,0,0,0.03\n");
  EXPECT_EQ(e.line, 2);
  EXPECT_EQ(e.field, "kind");
  EXPECT_NE(e.rule.find("dark (lens capped)"), std::string::npos) << e.rule;
}

TEST(GantryLog, ErrorsNameLineAndColumnAndListWhatIsMissing) {
  ErrorInfo e = ErrorOf("file,kind,exposure_s,timestamp\na.png,target,0.1,12:00\n");
  EXPECT_EQ(e.line, 1);
  EXPECT_NE(e.rule.find("missing column(s): azimuth_deg, elevation_deg"), std::string::npos) << e.rule;
  EXPECT_NE(e.rule.find("unknown column(s): timestamp"), std::string::npos) << e.rule;

  const std::string header = "file,kind,azimuth_deg,elevation_deg,exposure_s,roll_deg,gain\n";
  struct Case {
    std::string row, field, rule;
  };
  for (const Case& c : std::vector<Case>{
           {"a.png,target,0,-91,0.1,0,1", "elevation_deg", "must be in [-90, 90]"},
           {"a.png,target,0,0,0,0,1", "exposure_s", "must be positive"},
           {"a.png,target,0,0,fast,0,1", "exposure_s", "must be a number"},
           {"a.png,lamp,0,0,0.1,0,1", "kind", "must be target"},
           {",target,0,0,0.1,0,1", "file", "is empty"},
           {"a.png,target,0,0,0.1,2,1", "roll_deg", "no roll"},
           {"a.png,target,0,0,nan,0,1", "exposure_s", "must be"},
       }) {
    e = ErrorOf(header + "ok.png,target,0,0,0.1,0,1\n" + c.row + "\n");
    EXPECT_EQ(e.line, 3) << c.row;
    EXPECT_EQ(e.field, c.field) << c.row;
    EXPECT_NE(e.rule.find(c.rule), std::string::npos) << c.row << ": " << e.rule;
  }
  e = ErrorOf(header + "a.png,target,0,0,0.1,0,1\nb.png,luminance,0,0,0.1,0,2\n");
  EXPECT_EQ(e.field, "gain");
  EXPECT_EQ(e.line, 3);
  e = ErrorOf(header + "a.png,target,0,0\n");
  EXPECT_NE(e.rule.find("7 columns"), std::string::npos) << e.rule;
  EXPECT_EQ(ErrorOf("").rule.find("is empty"), 0u);
  EXPECT_NE(ErrorOf(header).rule.find("no rows"), std::string::npos);
  EXPECT_NE(ErrorOf(header + "\"a,b\".png,target,0,0,0.1,0,1\n").rule.find("quotes"), std::string::npos);
}

TEST(GantryLog, YamlLogReadsTheSameKeys) {
  const fs::path file = fs::temp_directory_path() / ("nfp_gantry_log_" + std::to_string(::getpid()) + ".yaml");
  WriteFileAtomic(file, std::string("frames:\n  - {File: b.png, kind: target, azimuth_deg: 10, elevation_deg: -45, "
                                    "exposure_s: 0.1}\n  - {file: l.png, kind: luminance, azimuth_deg: 10, "
                                    "elevation_deg: -45, exposure_s: 0.01}\n"));
  const GantryLog log = ReadGantryLog(file);
  ASSERT_EQ(log.rows.size(), 2u);
  EXPECT_EQ(log.rows[1].file, "l.png");
  EXPECT_EQ(log.rows[1].exposure_s, 0.01);
  WriteFileAtomic(file, std::string("frames:\n  - {file: b.png, kind: target, exposure_s: 0.1}\n"));
  try {
    ReadGantryLog(file);
    ADD_FAILURE() << "accepted a frame without angles";
  } catch (const Error& e) {
    EXPECT_EQ(e.info().line, 2);
    EXPECT_NE(e.info().rule.find("missing column(s): azimuth_deg, elevation_deg"), std::string::npos);
  }
  fs::remove(file);
}

// The fuzzer's seeds parse; its regressions parse or end in nfp::Error,
// through the harness the fuzzer runs.
TEST(GantryLogFuzz, SeedsParseAndRegressionsParseOrThrow) {
  int seeds = 0, regressions = 0;
  for (const auto& e : fs::directory_iterator(fs::path(NFP_FUZZ_DIR) / "corpus_gantry_log")) {
    EXPECT_TRUE(fuzz::FuzzGantryLog(ReadFile(e.path(), kMaxGantryLogBytes))) << e.path();
    ++seeds;
  }
  for (const auto& e : fs::directory_iterator(fs::path(NFP_FUZZ_DIR) / "regressions_gantry_log")) {
    fuzz::FuzzGantryLog(ReadFile(e.path(), kMaxGantryLogBytes));
    ++regressions;
  }
  EXPECT_GE(seeds, 2);
  EXPECT_GE(regressions, 2);
}

}  // namespace
}  // namespace nfp::acquisition
