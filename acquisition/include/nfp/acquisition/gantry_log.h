// A real gantry's log, as `nfp import` reads it: one row per image file with
// the gantry's angles and the exposure (docs/capture-format.md, "Importing").
//
// CSV: a header row of column names, then one row per image; comma
// separated, surrounding spaces trimmed, no quoting (a field cannot hold a
// comma or a quote), blank lines and lines starting with '#' skipped.
// YAML: {frames: [{file: ..., kind: ..., ...}, ...]} with the same names as
// keys. Names are matched without regard to case:
//   file            the image, relative to the images folder (required)
//   kind            target (board, lamp off), luminance (lamp on) or dark
//                   (lens capped: a dark frame, its angles and position
//                   not used) (required)
//   azimuth_deg     the azimuth encoder, capture.yaml's longitude_deg (required)
//   elevation_deg   the elevation encoder, capture.yaml's latitude_deg (required)
//   exposure_s      seconds (required)
//   position        integer, optional: rows with the same number form one
//                   position; without it, consecutive rows with the same
//                   angles do
//   roll_deg        optional; must be 0 (format 1 fixes the roll, gantry.h)
//   gain            optional, the camera's gain setting as logged; must be the
//                   same in every row (capture.yaml's sensor has one gain)
// Every error is an nfp::Error naming the file, line and column name; a
// header without the required columns names all that are missing.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace nfp::acquisition {

inline constexpr uint64_t kMaxGantryLogBytes = 16 << 20;  // a million rows of 16 bytes
inline constexpr int kMaxGantryLogRows = 1000000;

enum class LogFrameKind { kTarget, kLuminance, kDark };

struct GantryLogRow {
  int line = 0;  // 1-based line (CSV) of the row, for errors
  std::string file;
  LogFrameKind kind = LogFrameKind::kTarget;
  int position = -1;  // -1: not given
  double azimuth_deg = 0, elevation_deg = 0, roll_deg = 0;
  double exposure_s = 0;
  bool has_gain = false;
  double gain = 0;
};

struct GantryLog {
  std::string file;  // as read from, for errors
  std::vector<GantryLogRow> rows;
};

// Parses CSV text as if read from file `name`. Throws nfp::Error.
GantryLog ParseGantryLogCsv(const std::string& text, const std::string& name);
// Reads a .csv, or a .yaml / .yml log. Throws nfp::Error.
GantryLog ReadGantryLog(const std::filesystem::path& path);

}  // namespace nfp::acquisition
