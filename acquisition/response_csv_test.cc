#include "nfp/acquisition/response_csv.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "response_csv_fuzz.h"

namespace nfp::acquisition {
namespace {

namespace fs = std::filesystem;

ErrorInfo ErrorOf(const std::string& text) {
  try {
    ParseResponseCsv(text, "response.csv");
  } catch (const Error& e) {
    return e.info();
  }
  ADD_FAILURE() << "accepted:\n" << text;
  return {};
}

TEST(ResponseCsv, ColumnsInAnyCaseAndOrder) {
  const ResponseCurve c = ParseResponseCsv("# measured\n\nLinear_DN , RAW_DN\n0,0\n2100, 2000\n4400.5,4095\n", "r.csv");
  EXPECT_EQ(c.raw_dn, (std::vector<double>{0, 2000, 4095}));
  EXPECT_EQ(c.linear_dn, (std::vector<double>{0, 2100, 4400.5}));
}

TEST(ResponseCsv, ErrorsNameLineAndColumn) {
  const std::string header = "raw_dn,linear_dn\n";
  struct Case {
    std::string text;
    int line;
    std::string field, rule;
  };
  for (const Case& c : std::vector<Case>{
           {"raw_dn,dn\n0,0\n1,1\n", 1, "header", "unknown column"},
           {"raw_dn\n0\n1\n", 1, "header", "missing column linear_dn"},
           {"raw_dn,RAW_DN\n0,0\n", 1, "header", "column named twice"},
           {header + "0,0\n1\n", 3, "", "the header has 2 columns"},
           {header + "0,0\nten,1\n", 3, "raw_dn", "must be a number"},
           {header + "0,0\n1,inf\n", 3, "linear_dn", "must be finite"},
           {header + "0,0\n\n# skipped\n0,1\n", 5, "raw_dn", "strictly ascending"},
           {header + "0,5\n1,5\n", 3, "linear_dn", "monotonic"},
           {header + "0,0\n\"1\",1\n", 3, "", "quotes"},
       }) {
    const ErrorInfo e = ErrorOf(c.text);
    EXPECT_EQ(e.file, "response.csv") << c.text;
    EXPECT_EQ(e.line, c.line) << c.text;
    EXPECT_EQ(e.field, c.field) << c.text;
    EXPECT_NE(e.rule.find(c.rule), std::string::npos) << c.text << ": " << e.rule;
  }
  EXPECT_NE(ErrorOf("").rule.find("is empty"), std::string::npos);
  EXPECT_NE(ErrorOf(header + "0,0\n").rule.find("1 point(s)"), std::string::npos);
}

TEST(ResponseCsv, AtMostOnePointPer16BitCode) {
  std::string text = "raw_dn,linear_dn\n";
  for (size_t i = 0; i <= kMaxResponseCsvPoints; ++i) text += std::to_string(i) + "," + std::to_string(i) + "\n";
  const ErrorInfo e = ErrorOf(text);
  EXPECT_EQ(e.line, static_cast<int>(kMaxResponseCsvPoints) + 2);
  EXPECT_NE(e.rule.find("more than 65536 points"), std::string::npos) << e.rule;
}

TEST(ResponseCsv, ReadsOnlyCsvFilesThatExist) {
  const fs::path dir = fs::temp_directory_path() / ("nfp_response_csv_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  WriteFileAtomic(dir / "r.csv", std::string("raw_dn,linear_dn\n0,0\n4095,4400\n"));
  EXPECT_EQ(ReadResponseCsv(dir / "r.csv").linear_dn.back(), 4400);
  EXPECT_THROW(ReadResponseCsv(dir / "missing.csv"), Error);
  WriteFileAtomic(dir / "r.yaml", std::string("raw_dn: [0, 1]\n"));
  EXPECT_THROW(ReadResponseCsv(dir / "r.yaml"), Error);
  fs::remove_all(dir);
}

// The example in docs/capture-format.md ("Importing") is a response nfp import takes.
TEST(ResponseCsv, DocumentedExampleReads) {
  const std::string doc = ReadFile(fs::path(NFP_DOCS_DIR) / "capture-format.md", 1 << 20);
  const size_t marker = doc.find("ResponseCsv.DocumentedExampleReads");
  ASSERT_NE(marker, std::string::npos);
  const size_t begin = doc.find("```csv\n", marker);
  ASSERT_NE(begin, std::string::npos);
  const size_t end = doc.find("```", begin + 7);
  ASSERT_NE(end, std::string::npos);
  const ResponseCurve c = ParseResponseCsv(doc.substr(begin + 7, end - begin - 7), "capture-format.md");
  EXPECT_EQ(c.raw_dn, (std::vector<double>{0, 2000, 4095}));
  EXPECT_EQ(c.linear_dn, (std::vector<double>{0, 2100, 4400}));
}

// The fuzzer's seeds parse; its regressions parse or end in nfp::Error,
// through the harness the fuzzer runs.
TEST(ResponseCsvFuzz, SeedsParseAndRegressionsParseOrThrow) {
  int seeds = 0, regressions = 0;
  for (const auto& e : fs::directory_iterator(fs::path(NFP_FUZZ_DIR) / "corpus_response_csv")) {
    EXPECT_TRUE(fuzz::FuzzResponseCsv(ReadFile(e.path(), kMaxResponseCsvBytes))) << e.path();
    ++seeds;
  }
  for (const auto& e : fs::directory_iterator(fs::path(NFP_FUZZ_DIR) / "regressions_response_csv")) {
    fuzz::FuzzResponseCsv(ReadFile(e.path(), kMaxResponseCsvBytes));
    ++regressions;
  }
  EXPECT_GE(seeds, 2);
  EXPECT_GE(regressions, 3);
}

}  // namespace
}  // namespace nfp::acquisition
