#include "nfp/core/format.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <sstream>

namespace nfp {
namespace {

// The independent reference: iostream's fixed notation, which calibration
// used before core/format.h.
std::string StreamFixed(double x, int digits) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(digits);
  out << x;
  return out.str();
}

TEST(Format, FixedAgreesWithIostreamFixed) {
  for (double x : {0.0, -0.0, 1.0 / 3.0, -2.5, 12.345, 1e-9, 123456789.125, 1e300, -1e300,
                   std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()}) {
    for (int digits : {0, 1, 2, 4, 17}) EXPECT_EQ(Fixed(x, digits), StreamFixed(x, digits)) << x << " " << digits;
  }
  EXPECT_EQ(Fixed(std::nan(""), 2), StreamFixed(std::nan(""), 2));
}

TEST(Format, FixedIsNotCutShort) {
  // 1e300 with two decimals is 301 digits, a point and two more: beyond any
  // small fixed buffer.
  EXPECT_EQ(Fixed(1e300, 2).size(), 304u);
  EXPECT_EQ(Fixed(1e300, 2).substr(301), ".00");
}

TEST(Format, PercentHasTwoDecimalsAndTheSign) {
  EXPECT_EQ(Percent(0.1234), "12.34 %");
  EXPECT_EQ(Percent(-0.0266), "-2.66 %");
  EXPECT_EQ(Percent(1.0), "100.00 %");
}

}  // namespace
}  // namespace nfp
