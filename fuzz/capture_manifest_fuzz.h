// One input of the capture manifest fuzzer (capture_manifest_fuzzer.cc),
// shared with the test that replays fuzz/regressions_capture_manifest/
// (acquisition/capture_test.cc) so that a regression runs exactly as it
// crashed.
//
// ReadCaptureManifest reads DIR/capture.yaml and checks that the frames it
// names exist inside DIR, so the input is written as capture.yaml into a
// directory that also holds empty frame files under the names the simulator
// writes (intrinsics/view_NNNN.png, positions/NNNN/target.png,
// luminance_E.png and .exr, and the photometric section's
// calibration/dark_NNNN, flat and reference in both formats): more than the
// seeds name, so that mutated numbers still find files.
#pragma once

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "nfp/acquisition/capture_manifest.h"
#include "nfp/core/error.h"

namespace nfp::fuzz {

inline constexpr int kCaptureViews = 8;
inline constexpr int kCapturePositions = 4;
inline constexpr int kCaptureFramesPerPosition = 4;
inline constexpr int kCaptureDarks = 8;

// Creates the frame files under `dir` (which must exist). Throws
// std::runtime_error if one cannot be written (a broken harness).
inline void MakeFuzzCaptureDir(const std::filesystem::path& dir) {
  auto touch = [](const std::filesystem::path& path) {
    std::filesystem::create_directories(path.parent_path());
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + path.string());
  };
  auto numbered = [](int i) {
    const std::string s = std::to_string(i);
    return std::string(4 - s.size(), '0') + s;
  };
  for (int i = 0; i < kCaptureViews; ++i) touch(dir / "intrinsics" / ("view_" + numbered(i) + ".png"));
  for (int i = 0; i < kCapturePositions; ++i) {
    const std::filesystem::path p = dir / "positions" / numbered(i);
    touch(p / "target.png");
    for (int e = 0; e < kCaptureFramesPerPosition; ++e) {
      touch(p / ("luminance_" + std::to_string(e) + ".png"));
      touch(p / ("luminance_" + std::to_string(e) + ".exr"));
    }
  }
  for (const char* ext : {".png", ".exr"}) {
    for (int i = 0; i < kCaptureDarks; ++i) touch(dir / "calibration" / ("dark_" + numbered(i) + ext));
    touch(dir / "calibration" / (std::string("flat") + ext));
    touch(dir / "calibration" / (std::string("reference") + ext));
  }
}

// Writes `text` as `dir`/capture.yaml (dir made by MakeFuzzCaptureDir) and
// reads it. Returns false if the reader threw nfp::Error (bad input, the
// expected outcome), true if it parsed. Throws std::logic_error if the
// collecting reader (nfp check's) and the strict one disagree on whether the
// file is acceptable, or if what parsed breaks the reader's promises: a frame outside `dir` or missing, a position
// without a pose, a patch FindPatch does not find. Anything else the reader
// throws propagates (a bug).
inline bool FuzzCaptureManifest(const std::filesystem::path& dir, std::string_view text) {
  {
    std::ofstream out(dir / "capture.yaml", std::ios::binary | std::ios::trunc);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    if (!out) throw std::runtime_error("cannot write " + (dir / "capture.yaml").string());
  }
  // nfp check's reader (every problem) must accept exactly what the strict one does.
  std::vector<Error> problems;
  bool listed_none = false;
  try {
    acquisition::ReadCaptureManifest(dir, &problems);
    listed_none = problems.empty();
  } catch (const Error&) {
  }
  acquisition::CaptureManifest m;
  try {
    m = acquisition::ReadCaptureManifest(dir);
  } catch (const Error& e) {
    if (listed_none) throw std::logic_error("the check found no problem but the reader threw: " + std::string(e.what()));
    return false;
  }
  if (!listed_none) throw std::logic_error("the reader accepted what the check found problems in");
  const std::filesystem::path root = std::filesystem::absolute(dir);
  auto check = [&](const acquisition::CaptureFrame& f) {
    auto p = f.path.begin();
    for (auto d = root.begin(); d != root.end(); ++d, ++p) {
      if (p == f.path.end() || *p != *d) throw std::logic_error("frame outside the capture: " + f.path.string());
    }
    for (; p != f.path.end(); ++p) {
      if (*p == "..") throw std::logic_error("frame leaves the capture: " + f.path.string());
    }
    if (!std::filesystem::is_regular_file(f.path)) throw std::logic_error("no such frame: " + f.path.string());
  };
  for (const auto& f : m.intrinsics) check(f);
  for (size_t i = 0; i < m.positions.size(); ++i) {
    check(m.positions[i].target);
    for (const auto& f : m.positions[i].luminance) check(f);
    (void)m.NominalCameraFromLuminaire(i);
  }
  for (const auto& p : m.patches) {
    if (&m.FindPatch(p.name) != &p) throw std::logic_error("FindPatch misses patch " + p.name);
  }
  const acquisition::PhotometricCalibrationFrames& ph = m.photometric;
  for (const auto& f : ph.darks) check(f);
  if (ph.flat) check(ph.flat->frame);
  if (ph.reference) {
    check(ph.reference->frame);
    const acquisition::LuminanceReference& r = *ph.reference;
    if (r.width_px < 1 || r.height_px < 1 || r.x_px < 0 || r.y_px < 0 ||
        r.x_px + r.width_px > m.nominal_camera.width_px || r.y_px + r.height_px > m.nominal_camera.height_px) {
      throw std::logic_error("reference region outside the image");
    }
  }
  if (ph.response) {
    const auto& c = *ph.response;
    if (c.raw_dn.size() < 2 || c.raw_dn.size() != c.linear_dn.size()) throw std::logic_error("response curve sizes");
    for (size_t i = 1; i < c.raw_dn.size(); ++i) {
      if (!(c.raw_dn[i] > c.raw_dn[i - 1] && c.linear_dn[i] > c.linear_dn[i - 1])) {
        throw std::logic_error("response curve not ascending");
      }
    }
  }
  if (!ph.empty() && m.format_version < 2) throw std::logic_error("a photometric section in a version 1 file");
  return true;
}

}  // namespace nfp::fuzz
