#include "nfp/calibration/detect.h"

#include <gtest/gtest.h>

TEST(Placeholder, Builds) {}
