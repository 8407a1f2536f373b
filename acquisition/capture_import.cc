#include "nfp/acquisition/capture_import.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <sstream>

#include "nfp/acquisition/capture_manifest.h"
#include "nfp/acquisition/gantry_log.h"
#include "nfp/core/atomic_file.h"
#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/io/image.h"
#include "nfp/io/yaml.h"

namespace nfp::acquisition {
namespace {

namespace fs = std::filesystem;

constexpr uint64_t kMaxHeaderBytes = 1 << 20;

std::string Numbered(int i) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%04d", i);
  return buf;
}

// What the header says that conversion needs.
struct HeaderFacts {
  bool float_frames = false;
  int bit_depth = 12;
  int channels = 1;
};

HeaderFacts ReadHeaderFacts(const fs::path& header) {
  const io::YamlMap top = io::YamlMap::LoadFile(header);
  for (const char* key : {"intrinsics", "positions"}) {
    if (top.Has(key)) top.Fail(key, "must not be in the header: nfp import writes it from the log");
  }
  const io::YamlMap sensor = top.Map("sensor");
  HeaderFacts f;
  f.float_frames = sensor.Choice("luminance_frames", {"png16_dn", "exr_float_dn"}) == "exr_float_dn";
  f.bit_depth = sensor.Integer("bit_depth", 8, 16);
  f.channels = static_cast<int>(sensor.Strings("channels").size());
  return f;
}

[[noreturn]] void FailImage(const fs::path& file, const std::string& rule) {
  throw Error({.file = file.string(), .rule = rule});
}

// A board frame as 16-bit PNG (see the header comment).
void ConvertBoardFrame(const fs::path& from, const fs::path& to) {
  io::StoredImage img = io::ReadStoredImage(from);
  if (img.channels != 1 && img.channels != 3) FailImage(from, "a board frame must have 1 or 3 channels");
  if (img.type == io::StoredImage::Type::kFloat) FailImage(from, "a board frame must have 8- or 16-bit samples");
  if (img.type == io::StoredImage::Type::kUint8) {
    for (uint16_t& s : img.integers) s = static_cast<uint16_t>(s * 257);
  }
  io::WritePng16(to, img.integers.data(), img.width, img.height, img.channels);
}

// A luminance frame, its values kept (see the header comment).
void ConvertLuminanceFrame(const fs::path& from, const fs::path& to, const HeaderFacts& h) {
  io::StoredImage img = io::ReadStoredImage(from);
  if (img.channels != h.channels) {
    FailImage(from, "has " + std::to_string(img.channels) + " channels; the header's sensor.channels has " +
                        std::to_string(h.channels));
  }
  if (h.float_frames) {
    if (img.type != io::StoredImage::Type::kFloat) {
      FailImage(from, "has integer samples; the header says luminance_frames: exr_float_dn (float DN)");
    }
    io::WriteImage(to, img.floats.data(), img.width, img.height, img.channels, false);
    return;
  }
  if (img.type == io::StoredImage::Type::kFloat) {
    FailImage(from, "has float samples; the header says luminance_frames: png16_dn (use exr_float_dn)");
  }
  if (img.type == io::StoredImage::Type::kUint8) {
    if (h.bit_depth != 8) {
      FailImage(from, "has 8-bit samples; the header's sensor.bit_depth is " + std::to_string(h.bit_depth) +
                          " (8-bit files are DN of an 8-bit sensor)");
    }
    for (uint16_t& s : img.integers) s = static_cast<uint16_t>(s << 8);
  }
  io::WritePng16(to, img.integers.data(), img.width, img.height, img.channels);
}

struct Position {
  int index = 0;
  const GantryLogRow* target = nullptr;
  std::vector<const GantryLogRow*> luminance;
};

[[noreturn]] void FailRow(const GantryLog& log, const GantryLogRow& row, const std::string& field,
                          const std::string& rule) {
  throw Error({.file = log.file, .line = row.line, .field = field, .rule = rule});
}

// Rows into positions: by `position` when given (then in every row), else
// runs of consecutive rows with the same angles.
std::vector<Position> GroupPositions(const GantryLog& log) {
  const bool numbered = log.rows.front().position >= 0;
  std::map<int, Position> by_number;
  std::vector<Position> runs;
  for (const GantryLogRow& r : log.rows) {
    if ((r.position >= 0) != numbered) {
      FailRow(log, r, "position", "give a position number in every row or in none");
    }
    Position* p = nullptr;
    if (numbered) {
      p = &by_number[r.position];
      p->index = r.position;
    } else {
      const GantryLogRow* last = runs.empty() ? nullptr : (runs.back().target ? runs.back().target : runs.back().luminance[0]);
      if (!last || last->azimuth_deg != r.azimuth_deg || last->elevation_deg != r.elevation_deg) {
        runs.push_back(Position{.index = static_cast<int>(runs.size()), .target = nullptr, .luminance = {}});
      }
      p = &runs.back();
    }
    const GantryLogRow* first = p->target ? p->target : (p->luminance.empty() ? nullptr : p->luminance[0]);
    if (first && (first->azimuth_deg != r.azimuth_deg || first->elevation_deg != r.elevation_deg)) {
      FailRow(log, r, "azimuth_deg", "position " + std::to_string(p->index) + " has other angles on line " +
                                         std::to_string(first->line));
    }
    if (r.kind == LogFrameKind::kTarget) {
      if (p->target) FailRow(log, r, "kind", "a second target frame for position " + std::to_string(p->index));
      p->target = &r;
    } else {
      p->luminance.push_back(&r);
    }
  }
  std::vector<Position> out = numbered ? std::vector<Position>{} : std::move(runs);
  for (auto& [n, p] : by_number) out.push_back(std::move(p));
  for (Position& p : out) {
    const GantryLogRow& any = p.target ? *p.target : *p.luminance[0];
    if (!p.target) FailRow(log, any, "kind", "position " + std::to_string(p.index) + " has no target frame");
    if (p.luminance.empty()) FailRow(log, any, "kind", "position " + std::to_string(p.index) + " has no luminance frame");
    std::stable_sort(p.luminance.begin(), p.luminance.end(),
                     [](const GantryLogRow* a, const GantryLogRow* b) { return a->exposure_s < b->exposure_s; });
    for (size_t e = 1; e < p.luminance.size(); ++e) {
      if (p.luminance[e]->exposure_s == p.luminance[e - 1]->exposure_s) {
        FailRow(log, *p.luminance[e], "exposure_s",
                "the same exposure as line " + std::to_string(p.luminance[e - 1]->line) + ": a bracket's differ");
      }
    }
  }
  return out;
}

// The log's file, inside the images folder.
fs::path ImagePath(const GantryLog& log, const GantryLogRow& row, const fs::path& images) {
  const fs::path rel(row.file);
  if (rel.is_absolute()) FailRow(log, row, "file", "must be relative to --images");
  for (const auto& part : rel) {
    if (part == "..") FailRow(log, row, "file", "must not leave the --images folder ('..')");
  }
  const fs::path p = images / rel;
  if (!fs::is_regular_file(p)) FailRow(log, row, "file", "no such file: " + p.string());
  return p;
}

bool IsImageFile(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".tif" || ext == ".tiff";
}

}  // namespace

ImportSummary ImportCapture(const ImportOptions& o) {
  if (!fs::is_directory(o.images)) throw Error({.file = o.images.string(), .field = "--images", .rule = "is not a directory"});
  if (!o.intrinsics.empty() && !(o.intrinsics_exposure_s > 0)) {
    throw Error({.field = "--intrinsics-exposure", .rule = "--intrinsics needs the views' exposure in seconds (> 0)"});
  }
  const HeaderFacts facts = ReadHeaderFacts(o.header);
  std::string header = ReadFile(o.header, kMaxHeaderBytes);
  if (!header.empty() && header.back() != '\n') header += '\n';
  const int header_lines = static_cast<int>(std::count(header.begin(), header.end(), '\n'));
  const GantryLog log = ReadGantryLog(o.log);
  const std::vector<Position> positions = GroupPositions(log);

  if (fs::exists(o.output) && !(fs::is_directory(o.output) && fs::is_empty(o.output))) {
    throw Error({.file = o.output.string(), .rule = "already exists and is not an empty directory"});
  }
  StagingDirectory staging(o.output, "the capture");
  const fs::path& partial = staging.path();
  fs::create_directories(partial / "intrinsics");

  ImportSummary summary;
  std::ostringstream frames;
  frames << "intrinsics:";
  std::vector<fs::path> views;
  if (!o.intrinsics.empty()) {
    if (!fs::is_directory(o.intrinsics)) {
      throw Error({.file = o.intrinsics.string(), .field = "--intrinsics", .rule = "is not a directory"});
    }
    for (const auto& e : fs::directory_iterator(o.intrinsics)) {
      if (e.is_regular_file() && IsImageFile(e.path())) views.push_back(e.path());
    }
    std::sort(views.begin(), views.end());
  }
  if (views.empty()) frames << " []";
  frames << "\n";
  for (size_t i = 0; i < views.size(); ++i) {
    const std::string file = "intrinsics/view_" + Numbered(static_cast<int>(i)) + ".png";
    ConvertBoardFrame(views[i], partial / file);
    frames << "  - {file: " << file << ", exposure_s: " << io::YamlNumber(o.intrinsics_exposure_s) << "}\n";
    ++summary.frames;
  }
  summary.intrinsics_views = static_cast<int>(views.size());

  frames << "positions:\n";
  for (const Position& p : positions) {
    const std::string dir = "positions/" + Numbered(p.index);
    fs::create_directories(partial / dir);
    ConvertBoardFrame(ImagePath(log, *p.target, o.images), partial / dir / "target.png");
    frames << "  - index: " << p.index << "\n    latitude_deg: " << io::YamlNumber(p.target->elevation_deg)
           << "\n    longitude_deg: " << io::YamlNumber(p.target->azimuth_deg) << "\n    target: {file: " << dir
           << "/target.png, exposure_s: " << io::YamlNumber(p.target->exposure_s) << "}\n    luminance:\n";
    for (size_t e = 0; e < p.luminance.size(); ++e) {
      const std::string file = dir + "/luminance_" + std::to_string(e) + (facts.float_frames ? ".exr" : ".png");
      ConvertLuminanceFrame(ImagePath(log, *p.luminance[e], o.images), partial / file, facts);
      frames << "      - {file: " << file << ", exposure_s: " << io::YamlNumber(p.luminance[e]->exposure_s) << "}\n";
      ++summary.frames;
    }
    ++summary.frames;
  }
  summary.positions = static_cast<int>(positions.size());
  WriteFileAtomic(partial / "capture.yaml", header + frames.str());

  // What was written must be a capture nfp reads; a problem in the header's
  // part is reported at the header's own line.
  try {
    ReadCaptureManifest(partial);
  } catch (const Error& e) {
    ErrorInfo info = e.info();
    if (info.file == (partial / "capture.yaml").string()) {
      if (info.line > 0 && info.line <= header_lines) {
        info.file = o.header.string();
      } else {
        info.file = (o.output / "capture.yaml").string();
        info.rule += " (in the part nfp import writes from the log)";
      }
    }
    throw Error(info);
  }
  staging.Commit();
  return summary;
}

}  // namespace nfp::acquisition
