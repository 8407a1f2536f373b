#include "nfp/core/base64.h"

#include <gtest/gtest.h>

#include <string>

namespace nfp {
namespace {

// RFC 4648, section 10: the standard's own test vectors.
TEST(Base64, MatchesTheRfcTestVectors) {
  EXPECT_EQ(Base64(""), "");
  EXPECT_EQ(Base64("f"), "Zg==");
  EXPECT_EQ(Base64("fo"), "Zm8=");
  EXPECT_EQ(Base64("foo"), "Zm9v");
  EXPECT_EQ(Base64("foob"), "Zm9vYg==");
  EXPECT_EQ(Base64("fooba"), "Zm9vYmE=");
  EXPECT_EQ(Base64("foobar"), "Zm9vYmFy");
  EXPECT_EQ(Base64(std::string("\xff\x00\xfe", 3)), "/wD+");  // high bytes and a NUL
}

}  // namespace
}  // namespace nfp
