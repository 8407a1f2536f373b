#include "nfp/core/file_io.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "nfp/core/atomic_file.h"
#include "nfp/core/error.h"
#include "nfp/test_support/temp_path.h"

namespace nfp {
namespace {

TEST(FileIo, AtomicWriteReplacesAndLeavesNoTemporary) {
  const auto dir = test_support::UniqueTempPath("nfp_file_io_test");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto path = dir / "a.bin";
  WriteFileAtomic(path, std::string("first"));
  WriteFileAtomic(path, std::string("second"));
  EXPECT_EQ(ReadFile(path, 100), "second");
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) files += entry.is_regular_file();
  EXPECT_EQ(files, 1);
  EXPECT_THROW(ReadFile(path, 3), Error);
  EXPECT_THROW(WriteFileAtomic(dir / "missing" / "b.bin", std::string("x")), Error);
  EXPECT_EQ(ReadFile(path, 100), "second");
  std::filesystem::remove_all(dir);
}

TEST(FileIo, StreamedWriteAppearsOnlyOnCommit) {
  const auto dir = test_support::UniqueTempPath("nfp_file_io_stream_test");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto path = dir / "a.bin";
  WriteFileAtomic(path, std::string("old"));
  {
    AtomicFileWriter writer(path);
    writer.Append(std::string("new "));
    writer.Append(std::string("bytes"));
    EXPECT_EQ(writer.bytes_written(), 9u);
    EXPECT_EQ(ReadFile(path, 100), "old");  // not before Commit
  }  // destroyed without Commit: the old file stays, no temporary is left
  EXPECT_EQ(ReadFile(path, 100), "old");
  AtomicFileWriter writer(path);
  writer.Append(std::string("new "));
  writer.Append(std::string("bytes"));
  writer.Commit();
  EXPECT_EQ(ReadFile(path, 100), "new bytes");
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) files += entry.is_regular_file();
  EXPECT_EQ(files, 1);
  std::filesystem::remove_all(dir);
}

TEST(FileIo, StagedDirectoryAppearsOnlyOnCommit) {
  const auto dir = test_support::UniqueTempPath("nfp_file_io_staging_test");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "out");  // an empty target is replaced
  auto entries = [&] {
    int n = 0;
    for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++n;
    return n;
  };
  {
    StagingDirectory staging(dir / "out", "the test directory");
    WriteFileAtomic(staging.path() / "a.txt", std::string("a"));
    EXPECT_TRUE(std::filesystem::is_empty(dir / "out"));  // not before Commit
  }  // destroyed without Commit: the staging directory goes, the target stays
  EXPECT_TRUE(std::filesystem::is_empty(dir / "out"));
  EXPECT_EQ(entries(), 1);
  StagingDirectory staging(dir / "out", "the test directory");
  WriteFileAtomic(staging.path() / "a.txt", std::string("a"));
  staging.Commit();
  EXPECT_EQ(ReadFile(dir / "out" / "a.txt", 10), "a");
  EXPECT_EQ(entries(), 1);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace nfp
