// One input of the calibration.yaml fuzzer (calibration_yaml_fuzzer.cc),
// shared with the test that replays fuzz/regressions_calibration_yaml/
// (calibration/calibration_test.cc) so that a regression runs exactly as it
// crashed. ReadCalibrationYaml reads a path, so the input is written to a file.
#pragma once

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <string_view>

#include "nfp/calibration/calibration.h"
#include "nfp/core/error.h"

namespace nfp::fuzz {

// Writes `text` to `file` and reads it with ReadCalibrationYaml. Returns false
// if the reader threw nfp::Error (bad input, the expected outcome), true if
// it parsed; then what was read must write out (FormatCalibrationYaml) as a
// file the reader takes back, else std::logic_error (not the same text: poses
// are stored as rotation matrices, so rvec comes back to an ulp or two).
// Anything else the reader throws propagates (a bug).
inline bool FuzzCalibrationYaml(const std::filesystem::path& file, std::string_view text) {
  auto write = [&file](std::string_view bytes) {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw std::runtime_error("cannot write " + file.string());
  };
  write(text);
  calibration::Calibration c;
  try {
    c = calibration::ReadCalibrationYaml(file);
  } catch (const Error&) {
    return false;
  }
  (void)c.GlobalParameters();
  const std::string again = calibration::FormatCalibrationYaml(c);
  write(again);
  try {
    (void)calibration::ReadCalibrationYaml(file);
  } catch (const Error& e) {
    throw std::logic_error(std::string("what the reader took, written out, is refused: ") + e.what());
  }
  return true;
}

}  // namespace nfp::fuzz
