#include "nfp/acquisition/capture_import.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <optional>
#include <sstream>
#include <utility>

#include "nfp/acquisition/capture_manifest.h"
#include "nfp/acquisition/gantry_log.h"
#include "nfp/acquisition/response_csv.h"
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
  int format_version = 1;
  bool photometric = false;  // the header has its own photometric section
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
  f.format_version = top.Integer("format_version", 1, 1000);
  f.photometric = top.Has("photometric");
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
// The positions point into `log`, which must outlive them; its dark rows
// (LogWithoutDarks) must be gone.
std::vector<Position> GroupPositions(const GantryLog& log) {
  if (log.rows.empty()) throw Error({.file = log.file, .field = "kind", .rule = "no target or luminance rows"});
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

GantryLog LogWithoutDarks(const GantryLog& all) {
  GantryLog log{all.file, {}};
  for (const GantryLogRow& r : all.rows) {
    if (r.kind != LogFrameKind::kDark) log.rows.push_back(r);
  }
  return log;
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

// The photometric section from the log's dark rows and the flat and
// reference options (see the header comment).
void ImportPhotometric(const ImportOptions& o, const GantryLog& log, const HeaderFacts& facts,
                       const std::optional<ResponseCurve>& response, const fs::path& partial, std::ostringstream* out,
                       ImportSummary* summary) {
  std::vector<const GantryLogRow*> darks;
  for (const GantryLogRow& r : log.rows) {
    if (r.kind == LogFrameKind::kDark) darks.push_back(&r);
  }
  if (!o.flat.empty() && !(o.flat_exposure_s > 0)) {
    throw Error({.field = "--flat-exposure", .rule = "--flat needs the flat's exposure in seconds (> 0)"});
  }
  if (!o.reference.empty()) {
    if (!(o.reference_exposure_s > 0)) {
      throw Error({.field = "--reference-exposure", .rule = "--reference needs its exposure in seconds (> 0)"});
    }
    if (o.reference_region_px.size() != 4) {
      throw Error({.field = "--reference-region", .rule = "--reference needs the patch's pixels: X,Y,WIDTH,HEIGHT"});
    }
    if (!(o.reference_luminance_cd_m2 > 0)) {
      throw Error({.field = "--reference-luminance", .rule = "--reference needs the patch's luminance in cd/m^2 (> 0)"});
    }
  }
  if (darks.empty() && o.flat.empty() && o.reference.empty() && o.response.empty()) {
    if (!o.darks.empty()) throw Error({.field = "--darks", .rule = "the log has no dark rows (kind dark) to find there"});
    return;
  }
  if (facts.format_version < 2) {
    throw Error({.file = o.header.string(), .field = "format_version",
                 .rule = "must be 2: dark frames, a flat, a response or a reference go into the photometric section"});
  }
  if (facts.photometric) {
    throw Error({.file = o.header.string(), .field = "photometric",
                 .rule = "nfp import writes this section from the log's darks, --flat, --response and --reference; "
                         "give them there or the whole section in the header, not both"});
  }
  fs::create_directories(partial / "calibration");
  const std::string ext = facts.float_frames ? ".exr" : ".png";
  *out << "photometric:\n";
  if (!darks.empty()) {
    const fs::path folder = o.darks.empty() ? o.images : o.darks;
    *out << "  darks:\n";
    for (size_t i = 0; i < darks.size(); ++i) {
      const std::string file = "calibration/dark_" + Numbered(static_cast<int>(i)) + ext;
      ConvertLuminanceFrame(ImagePath(log, *darks[i], folder), partial / file, facts);
      *out << "    - {file: " << file << ", exposure_s: " << io::YamlNumber(darks[i]->exposure_s) << "}\n";
      ++summary->frames;
      ++summary->dark_frames;
    }
  }
  if (!o.flat.empty()) {
    if (!fs::is_regular_file(o.flat)) throw Error({.file = o.flat.string(), .field = "--flat", .rule = "no such file"});
    const std::string file = "calibration/flat" + ext;
    ConvertLuminanceFrame(o.flat, partial / file, facts);
    *out << "  flat: {file: " << file << ", exposure_s: " << io::YamlNumber(o.flat_exposure_s)
         << ", frames_averaged: " << o.flat_frames_averaged << "}\n";
    ++summary->frames;
  }
  if (response) {
    // Block style with flow lists, as the simulator's YAML emitter writes it.
    *out << "  response:\n";
    for (const auto& [key, values] :
         {std::pair{"raw_dn", &response->raw_dn}, std::pair{"linear_dn", &response->linear_dn}}) {
      *out << "    " << key << ": [";
      for (size_t i = 0; i < values->size(); ++i) *out << (i ? ", " : "") << io::YamlNumber((*values)[i]);
      *out << "]\n";
    }
  }
  if (!o.reference.empty()) {
    if (!fs::is_regular_file(o.reference)) {
      throw Error({.file = o.reference.string(), .field = "--reference", .rule = "no such file"});
    }
    const std::string file = "calibration/reference" + ext;
    ConvertLuminanceFrame(o.reference, partial / file, facts);
    const std::vector<int>& r = o.reference_region_px;
    *out << "  reference: {file: " << file << ", exposure_s: " << io::YamlNumber(o.reference_exposure_s)
         << ", region_px: [" << r[0] << ", " << r[1] << ", " << r[2] << ", " << r[3]
         << "], luminance_cd_m2: " << io::YamlNumber(o.reference_luminance_cd_m2)
         << ", uncertainty_rel: " << io::YamlNumber(o.reference_uncertainty_rel) << "}\n";
    ++summary->frames;
  }
}

std::string Plain(double x) { return io::YamlNumber(x); }

}  // namespace

void ExportGenericLayout(const fs::path& capture_dir, const fs::path& output) {
  const CaptureManifest m = ReadCaptureManifest(capture_dir);
  if (m.photometric.responsivity_uncertainty_rel > 0) {
    throw Error({.file = (capture_dir / "capture.yaml").string(), .field = "photometric",
                 .rule = "has a stated responsivity uncertainty, which nfp import does not write"});
  }
  if (fs::exists(output) && !(fs::is_directory(output) && fs::is_empty(output))) {
    throw Error({.file = output.string(), .rule = "already exists and is not an empty directory"});
  }
  StagingDirectory staging(output, "the generic layout");
  const fs::path& out = staging.path();
  for (const char* d : {"images", "intrinsics", "darks"}) fs::create_directories(out / d);
  const std::string ext = m.luminance_format == PixelFormat::kExrFloat ? ".exr" : ".png";
  std::ostringstream csv, args;
  csv << "file,kind,position,azimuth_deg,elevation_deg,exposure_s\n";
  for (const CapturePosition& p : m.positions) {
    const std::string base = "p" + Numbered(p.index);
    const std::string angles = Plain(p.nominal_angles.longitude_deg) + "," + Plain(p.nominal_angles.latitude_deg);
    fs::copy_file(p.target.path, out / "images" / (base + "_target.png"));
    csv << base << "_target.png,target," << p.index << "," << angles << "," << Plain(p.target.exposure_s) << "\n";
    for (size_t e = 0; e < p.luminance.size(); ++e) {
      const std::string file = base + "_lamp_" + std::to_string(e) + ext;
      fs::copy_file(p.luminance[e].path, out / "images" / file);
      csv << file << ",luminance," << p.index << "," << angles << "," << Plain(p.luminance[e].exposure_s) << "\n";
    }
  }
  const PhotometricCalibrationFrames& ph = m.photometric;
  for (size_t i = 0; i < ph.darks.size(); ++i) {
    const std::string file = "dark_" + Numbered(static_cast<int>(i)) + ext;
    fs::copy_file(ph.darks[i].path, out / "darks" / file);
    csv << file << ",dark,0,0,0," << Plain(ph.darks[i].exposure_s) << "\n";
  }
  WriteFileAtomic(out / "positions.csv", csv.str());
  args << "--images\nimages\n--log\npositions.csv\n--header\nheader.yaml\n";
  if (!m.intrinsics.empty()) {
    for (size_t i = 0; i < m.intrinsics.size(); ++i) {
      fs::copy_file(m.intrinsics[i].path, out / "intrinsics" / ("view_" + Numbered(static_cast<int>(i)) + ".png"));
    }
    args << "--intrinsics\nintrinsics\n--intrinsics-exposure\n" << Plain(m.intrinsics[0].exposure_s) << "\n";
  }
  if (!ph.darks.empty()) args << "--darks\ndarks\n";
  if (ph.flat) {
    fs::copy_file(ph.flat->frame.path, out / ("flat" + ext));
    args << "--flat\nflat" << ext << "\n--flat-exposure\n" << Plain(ph.flat->frame.exposure_s) << "\n--flat-frames\n"
         << ph.flat->frames_averaged << "\n";
  }
  if (ph.reference) {
    const LuminanceReference& r = *ph.reference;
    fs::copy_file(r.frame.path, out / ("reference" + ext));
    args << "--reference\nreference" << ext << "\n--reference-exposure\n" << Plain(r.frame.exposure_s)
         << "\n--reference-region\n" << r.x_px << "," << r.y_px << "," << r.width_px << "," << r.height_px
         << "\n--reference-luminance\n" << Plain(r.luminance_cd_m2) << "\n--reference-uncertainty\n"
         << Plain(r.uncertainty_rel) << "\n";
  }
  if (ph.response) {
    std::string table = "raw_dn,linear_dn\n";
    for (size_t i = 0; i < ph.response->raw_dn.size(); ++i) {
      table += Plain(ph.response->raw_dn[i]) + "," + Plain(ph.response->linear_dn[i]) + "\n";
    }
    WriteFileAtomic(out / "response.csv", table);
    args << "--response\nresponse.csv\n";
  }
  WriteFileAtomic(out / "import_args.txt", args.str());
  std::string manifest = ReadFile(capture_dir / "capture.yaml", uint64_t{256} << 20);
  const size_t simulated = manifest.find("simulated: true\n");
  if (simulated != std::string::npos) manifest.erase(simulated, 16);
  const size_t lists = manifest.find("\nintrinsics:");
  if (lists == std::string::npos) {
    throw Error({.file = (capture_dir / "capture.yaml").string(), .field = "intrinsics",
                 .rule = "the header ends at the intrinsics list, which must start a line"});
  }
  WriteFileAtomic(out / "header.yaml", manifest.substr(0, lists + 1));
  staging.Commit();
}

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
  const GantryLog frames_log = LogWithoutDarks(log);
  const std::vector<Position> positions = GroupPositions(frames_log);
  // Read before any frame is converted: a bad table fails in a moment, not after the images.
  const std::optional<ResponseCurve> response =
      o.response.empty() ? std::nullopt : std::optional<ResponseCurve>(ReadResponseCsv(o.response));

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
  ImportPhotometric(o, log, facts, response, partial, &frames, &summary);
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
