#include "nfp/core/grid.h"

#include <gtest/gtest.h>

#include <cmath>

#include "nfp/core/error.h"

namespace nfp {
namespace {

TEST(GridShape, RejectsNonPowersOfTwoAndHugeGrids) {
  EXPECT_NO_THROW(MakeGridShape(32, 32, 16, 1));
  EXPECT_THROW(MakeGridShape(3, 4, 4, 4), Error);
  EXPECT_THROW(MakeGridShape(0, 4, 4, 4), Error);
  EXPECT_THROW(MakeGridShape(8192, 1, 1, 1), Error);
  EXPECT_THROW(MakeGridShape(4096, 4096, 4096, 1), Error);  // 2^36 samples
  try {
    MakeGridShape(4, 6, 4, 4);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.info().field, "grid.nv");
    EXPECT_EQ(e.info().value, "6");
  }
}

TEST(GridShape, IndexIsUFastest) {
  const GridShape s{{4, 2, 8, 2}};
  EXPECT_EQ(s.Index(1, 0, 0, 0), 1);
  EXPECT_EQ(s.Index(0, 1, 0, 0), 4);
  EXPECT_EQ(s.Index(0, 0, 1, 0), 8);
  EXPECT_EQ(s.Index(0, 0, 0, 1), 64);
}

TEST(LightField, CheckFiniteNamesTheSample) {
  LightField f(GridShape{{2, 2, 2, 2}}, 3);
  EXPECT_NO_THROW(f.CheckFinite("x"));
  f.at(1, 0, 1, 0, 2) = std::nanf("");
  try {
    f.CheckFinite("in.npy");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.info().value, "NaN");
    EXPECT_NE(e.info().field.find("u=1, v=0, kappa=1, lambda=0, channel=2"), std::string::npos);
  }
}

TEST(LightField, TakesDataAlreadyLaidOutWithoutCopying) {
  const GridShape shape{{2, 2, 2, 2}};
  std::vector<float> data(16 * 2);
  for (size_t i = 0; i < data.size(); ++i) data[i] = static_cast<float>(i);
  const float* held = data.data();
  const LightField f(shape, 2, std::move(data));
  EXPECT_EQ(f.data().data(), held);  // moved, not copied
  EXPECT_EQ(f.at(1, 0, 1, 0, 1), static_cast<float>(16 + shape.Index(1, 0, 1, 0)));
  EXPECT_THROW(LightField(GridShape{{3, 2, 2, 2}}, 1, std::vector<float>(24)), Error);
  EXPECT_DEATH(LightField(shape, 1, std::vector<float>(15)), "");  // a wrong size is a bug, not bad input
}

}  // namespace
}  // namespace nfp
