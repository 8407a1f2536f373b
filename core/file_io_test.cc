#include "nfp/core/file_io.h"

#include <gtest/gtest.h>

#include <filesystem>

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

}  // namespace
}  // namespace nfp
