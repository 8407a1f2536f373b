#include "nfp/pipeline/stage_cache.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <map>

#include "nfp/core/error.h"
#include "nfp/core/file_io.h"

namespace nfp::pipeline {
namespace {

namespace fs = std::filesystem;

// Every file under `dir` (relative path -> bytes).
std::map<std::string, std::string> Snapshot(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) out[fs::relative(e.path(), dir).string()] = ReadFile(e.path(), 1 << 20);
  }
  return out;
}

class StageCache : public testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("nfp_stage_cache_test_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
    out_ = root_ / "out";
  }
  void TearDown() override { fs::remove_all(root_); }
  // Siblings of out/ (a staging directory left behind would show here).
  int Entries() const { return static_cast<int>(std::distance(fs::directory_iterator(root_), fs::directory_iterator())); }

  fs::path root_, out_;
};

TEST_F(StageCache, KeysFollowContentNotPaths) {
  WriteFileAtomic(root_ / "a.bin", std::string("hello"));
  WriteFileAtomic(root_ / "b.bin", std::string("hello"));
  StageKey a("s"), b("s"), c("s"), d("t");
  a.AddFile("frame", root_ / "a.bin");
  b.AddFile("frame", root_ / "b.bin");
  WriteFileAtomic(root_ / "b.bin", std::string("hellp"));
  c.AddFile("frame", root_ / "b.bin");
  d.AddFile("frame", root_ / "a.bin");
  EXPECT_EQ(a.value(), b.value());
  EXPECT_NE(a.value(), c.value());
  EXPECT_NE(a.value(), d.value());
  // Length-prefixed items: ("ab", "c") is not ("a", "bc").
  StageKey e("s"), f("s");
  e.Add("ab", "c");
  f.Add("a", "bc");
  EXPECT_NE(e.value(), f.value());
  EXPECT_THROW(HashFile(root_ / "missing"), Error);
}

TEST_F(StageCache, RecordsAreReusedUntilAnOutputChanges) {
  StageKey key("calibrate");
  key.Add("config", "x");
  {
    Workspace ws(out_);
    EXPECT_FALSE(ws.Reusable("calibrate", key));
    WriteFileAtomic(ws.dir() / "calibration.yaml", std::string("a: 1\n"));
    ws.Record("calibrate", key, {"calibration.yaml"}, 0.5, {{"note", "first"}});
    ws.Commit();
  }
  EXPECT_EQ(Entries(), 1);
  ASSERT_TRUE(fs::exists(out_ / "calibration.yaml"));
  {
    Workspace ws(out_);
    const auto record = ws.Reusable("calibrate", key);
    ASSERT_TRUE(record);
    EXPECT_EQ((*record)["summary"]["note"], "first");
    StageKey other("calibrate");
    other.Add("config", "y");
    EXPECT_FALSE(ws.Reusable("calibrate", other));
    // A damaged output is not reused.
    WriteFileAtomic(ws.dir() / "calibration.yaml", std::string("a: 2\n"));
    EXPECT_FALSE(ws.Reusable("calibrate", key));
    // Not committed: out/ keeps the old file.
  }
  EXPECT_EQ(ReadFile(out_ / "calibration.yaml", 100), "a: 1\n");
  EXPECT_EQ(Entries(), 1);
}

TEST_F(StageCache, AFailedRunLeavesTheDirectoryAsItWas) {
  StageKey key("encode");
  {
    Workspace ws(out_);
    WriteFileAtomic(ws.dir() / "lamp.wlf", std::string("old bytes"));
    ws.Record("encode", key, {"lamp.wlf"}, 0, {});
    ws.Commit();
  }
  const auto before = Snapshot(out_);
  try {
    Workspace ws(out_);
    ws.Forget("encode");
    EXPECT_FALSE(fs::exists(ws.dir() / "lamp.wlf"));
    WriteFileAtomic(ws.dir() / "lamp.wlf", std::string("half"));
    throw Error({.rule = "the stage failed"});
  } catch (const Error&) {
  }
  EXPECT_EQ(Snapshot(out_), before);
  EXPECT_EQ(Entries(), 1);
  // A successful rerun replaces the contents whole.
  {
    Workspace ws(out_);
    ws.Forget("encode");
    WriteFileAtomic(ws.dir() / "other.wlf", std::string("new"));
    ws.Record("encode", key, {"other.wlf"}, 0, {});
    ws.Commit();
  }
  EXPECT_FALSE(fs::exists(out_ / "lamp.wlf"));
  EXPECT_EQ(ReadFile(out_ / "other.wlf", 100), "new");
  EXPECT_EQ(Entries(), 1);
}

TEST_F(StageCache, RefusesAFolderItDidNotWrite) {
  fs::create_directories(out_);
  WriteFileAtomic(out_ / "thesis.tex", std::string("precious"));
  EXPECT_THROW(Workspace ws(out_), Error);
  EXPECT_EQ(ReadFile(out_ / "thesis.tex", 100), "precious");
  WriteFileAtomic(root_ / "file", std::string("x"));
  EXPECT_THROW(Workspace ws(root_ / "file"), Error);
}

}  // namespace
}  // namespace nfp::pipeline
