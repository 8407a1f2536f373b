// Editing the text of sim_rigs/default.yaml in tests: the shared way to shrink
// the default rig to test size (fewer positions, a smaller camera). Each edit
// must find its text, so a change to the default rig fails the tests that
// depend on it instead of silently testing another rig.
#pragma once

#include <gtest/gtest.h>

#include <sstream>
#include <string>

namespace nfp::test_support {

// `text` with the first `from` replaced by `to`; a test failure if absent.
inline std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// The default rig's 640 x 480 camera (fx = fy = 700, principal point at the
// centre) divided by `divisor`: the same field of view at a lower resolution.
inline std::string ShrinkDefaultCamera(std::string text, int divisor) {
  auto number = [](double x) {
    std::ostringstream out;
    out << x;
    return out.str();
  };
  const int w = 640 / divisor, h = 480 / divisor;
  text = Replace(text, "width_px: 640", "width_px: " + std::to_string(w));
  text = Replace(text, "height_px: 480", "height_px: " + std::to_string(h));
  text = Replace(text, "fx: 700", "fx: " + number(700.0 / divisor));
  text = Replace(text, "fy: 700", "fy: " + number(700.0 / divisor));
  text = Replace(text, "cx: 319.5", "cx: " + number((w - 1) / 2.0));
  text = Replace(text, "cy: 239.5", "cy: " + number((h - 1) / 2.0));
  return text;
}

}  // namespace nfp::test_support
