#include "nfp/codec/wlf.h"

#include <xxhash.h>
// NFP_WLF_NO_ZSTD: the browser's build (viewer/wasm/), which is sent files
// whose sections are stored uncompressed (SerializeWlf level 0) and has no
// zstd to link; it refuses a zstd section by name.
#ifndef NFP_WLF_NO_ZSTD
#include <zstd.h>
#endif

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

#include "nfp/core/error.h"
#include "nfp/core/file_io.h"

namespace nfp::codec {
namespace {

constexpr char kMagic[8] = {'\x89', 'W', 'L', 'F', '\r', '\n', '\x1a', '\n'};
constexpr size_t kSectionHeaderBytes = 4 + 4 + 8 + 8 + 8;
constexpr uint32_t kKnownFlags = kWlfFlagZstd | kWlfFlagOptional;
// The stored colour basis must be the one this reader computes; it is built
// from exact constants with correctly rounded operations, so only a compiler's
// contraction choices (FMA) can move an entry, by a few ulp of values <= 1.
constexpr double kBasisTolerance = 1e-12;  // worst case, absolute

using Tag = std::array<char, 4>;
constexpr Tag kTagHead = {'H', 'E', 'A', 'D'};
constexpr Tag kTagTopo = {'T', 'O', 'P', 'O'};
constexpr Tag kTagVals = {'V', 'A', 'L', 'S'};

// Printable form of a tag read from a file (it may be any bytes).
std::string TagName(std::string_view tag) {
  std::string out;
  for (unsigned char c : tag) {
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      static constexpr char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  return out;
}
std::string TagName(const Tag& tag) { return TagName(std::string_view(tag.data(), tag.size())); }

// ---------------------------------------------------------------------------
// Writing: explicit little-endian bytes, independent of the host's layout.

class ByteWriter {
 public:
  void U8(uint32_t v) {
    NFP_CHECK_LE(v, 0xffu);
    out_.push_back(static_cast<char>(v));
  }
  void U16(uint32_t v) {
    NFP_CHECK_LE(v, 0xffffu);
    PutLe(v, 2);
  }
  void U32(uint64_t v) {
    NFP_CHECK_LE(v, 0xffffffffu);
    PutLe(v, 4);
  }
  void U64(uint64_t v) { PutLe(v, 8); }
  void I64(int64_t v) { PutLe(static_cast<uint64_t>(v), 8); }
  void F64(double v) { PutLe(std::bit_cast<uint64_t>(v), 8); }
  void Bytes(std::string_view bytes) { out_.append(bytes); }
  void String(const std::string& s, uint32_t limit) {
    NFP_CHECK_LE(s.size(), size_t{limit});
    U32(s.size());
    Bytes(s);
  }
  std::string& str() { return out_; }

 private:
  void PutLe(uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) out_.push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
  }
  std::string out_;
};

uint64_t LoadLe(const unsigned char* p, int bytes) {
  uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= uint64_t{p[i]} << (8 * i);
  return v;
}

uint64_t ZigZag(int64_t q) {
  return (static_cast<uint64_t>(q) << 1) ^ static_cast<uint64_t>(q >> 63);
}
int64_t UnZigZag(uint64_t z) {
  return static_cast<int64_t>(z >> 1) ^ -static_cast<int64_t>(z & 1);
}

// The value a quantized coefficient has in memory and after reading.
float Dequantize(int64_t q, double step) {
  return static_cast<float>(static_cast<double>(q) * step);
}

#ifndef NFP_WLF_NO_ZSTD
constexpr int kMaxZstdLevel = 22;  // ZSTD_maxCLevel() of every zstd since 1.3
std::string Compress(std::string_view raw, int level) {
  std::string out(ZSTD_compressBound(raw.size()), '\0');
  const size_t n = ZSTD_compress(out.data(), out.size(), raw.data(), raw.size(), level);
  if (ZSTD_isError(n)) {
    internal::CheckFailed(__FILE__, __LINE__,
                          std::string("ZSTD_compress failed: ") + ZSTD_getErrorName(n));
  }
  out.resize(n);
  return out;
}
#else
constexpr int kMaxZstdLevel = 22;
std::string Compress(std::string_view, int) {
  throw Error({.field = "zstd_level", .rule = "this build has no zstd: only level 0 (sections stored uncompressed)"});
}
#endif

void AppendSection(ByteWriter& file, const Tag& tag, std::string_view raw, bool zstd, int level) {
  std::string compressed;
  std::string_view stored = raw;
  if (zstd) {
    compressed = Compress(raw, level);
    stored = compressed;
  }
  file.Bytes(std::string_view(tag.data(), tag.size()));
  file.U32(zstd ? kWlfFlagZstd : 0u);
  file.U64(stored.size());
  file.U64(raw.size());
  file.U64(XXH64(stored.data(), stored.size(), 0));
  file.Bytes(stored);
}

std::string EncodeHead(const CompressedLightField& field) {
  ByteWriter w;
  for (int a = 0; a < kNumAxes; ++a) w.U8(static_cast<uint32_t>(field.shape().log2()[a]));
  w.U8(static_cast<uint32_t>(field.channels()));
  w.U8(static_cast<uint32_t>(field.colour_mode()));
  for (const auto& row : field.coded_from_input())
    for (double x : row) w.F64(x);
  const Patch& patch = field.patch();
  w.String(patch.name, kWlfMaxNameBytes);
  for (const Eigen::Vector3d* v : {&patch.origin, &patch.tangent, &patch.normal})
    for (int i = 0; i < 3; ++i) w.F64((*v)[i]);
  w.F64(patch.width_m);
  w.F64(patch.height_m);
  w.String(field.units(), kWlfMaxUnitsBytes);
  w.U32(field.trees().size());
  for (size_t t = 0; t < field.trees().size(); ++t) {
    const CoefficientTree& tree = field.trees()[t];
    const std::vector<double>& steps = field.quantization()[t].level_step;
    NFP_CHECK_EQ(static_cast<int>(steps.size()), tree.levels().levels());
    w.U8(static_cast<uint32_t>(field.tree_first_channel(t)));
    w.U8(static_cast<uint32_t>(tree.channels()));
    w.U64(tree.nodes());
    w.U64(tree.slots());
    w.U8(static_cast<uint32_t>(steps.size()));
    for (double s : steps) w.F64(s);
  }
  const EncodeStats& s = field.stats();
  w.I64(s.coefficients);
  w.I64(s.nonzero_coefficients);
  w.I64(s.kept_coefficients);
  w.I64(s.nodes);
  w.F64(s.data_rms);
  w.F64(s.threshold_rms);
  w.F64(s.quantization_rms);
  w.F64(s.predicted_rms);
  w.F64(s.predicted_relative_rms);
  NFP_CHECK_LE(w.str().size(), kWlfMaxHeadBytes);
  return std::move(w.str());
}

std::string EncodeTopo(const CoefficientTree& tree) {
  ByteWriter w;
  for (const CoefficientTree::Node& node : tree.node_records()) w.U16(node.value_mask);
  const int finest = tree.levels().levels() - 1;
  for (size_t i = 0; i < tree.nodes(); ++i)
    if (tree.node_level(i) < finest) w.U16(tree.child_mask(i));
  return std::move(w.str());
}

// Leading byte: width w of the quantized integers. Then the quantized values
// (slots of levels with a step > 0, slot order, channels per slot) as w byte
// planes, then the float32 values (the other slots) as 4 byte planes.
std::string EncodeVals(const CoefficientTree& tree, const std::vector<double>& steps) {
  const int channels = tree.channels();
  std::vector<uint64_t> zigzag;
  std::vector<uint32_t> floats;
  zigzag.reserve(tree.values().size());
  for (size_t node = 0; node < tree.nodes(); ++node) {
    const double step = steps[tree.node_level(node)];
    const size_t first = tree.first_value(node);
    const size_t count = static_cast<size_t>(std::popcount(tree.value_mask(node)));
    for (size_t k = first * channels; k < (first + count) * channels; ++k) {
      const float value = tree.values()[k];
      if (step > 0.0) {
        const int64_t q = std::llround(static_cast<double>(value) / step);
        // The codec stores float(q * step); anything else would not survive the file.
        NFP_CHECK_EQ(Dequantize(q, step), value);
        zigzag.push_back(ZigZag(q));
      } else {
        floats.push_back(std::bit_cast<uint32_t>(value));
      }
    }
  }
  uint64_t largest = 0;
  for (uint64_t z : zigzag) largest = std::max(largest, z);
  NFP_CHECK_LE(largest, uint64_t{0xffffffffu});
  int width = 1;
  while (width < 4 && (largest >> (8 * width)) != 0) ++width;

  std::string out;
  out.reserve(1 + zigzag.size() * width + floats.size() * 4);
  out.push_back(static_cast<char>(width));
  for (int b = 0; b < width; ++b)
    for (uint64_t z : zigzag) out.push_back(static_cast<char>((z >> (8 * b)) & 0xffu));
  for (int b = 0; b < 4; ++b)
    for (uint32_t f : floats) out.push_back(static_cast<char>((f >> (8 * b)) & 0xffu));
  return out;
}

// ---------------------------------------------------------------------------
// Reading.

struct Context {
  const std::string& file;
  std::string section;

  [[noreturn]] void Fail(const std::string& field, const std::string& value,
                         const std::string& rule) const {
    throw Error({.file = file, .section = section, .field = field, .value = value, .rule = rule});
  }
  [[noreturn]] void Fail(const std::string& field, const std::string& rule) const {
    Fail(field, "", rule);
  }
};

// Runs fn; an nfp::Error from it (a validator elsewhere) gets this file and
// section where it named none.
template <typename Fn>
auto WithContext(const Context& ctx, Fn&& fn) {
  try {
    return fn();
  } catch (const Error& e) {
    ErrorInfo info = e.info();
    if (info.file.empty()) info.file = ctx.file;
    if (info.section.empty()) info.section = ctx.section;
    throw Error(std::move(info));
  }
}

class ByteReader {
 public:
  ByteReader(std::string_view bytes, const Context& ctx) : bytes_(bytes), ctx_(ctx) {}

  size_t remaining() const { return bytes_.size() - pos_; }
  size_t position() const { return pos_; }

  std::string_view Take(size_t n, const std::string& field) {
    if (n > remaining()) {
      ctx_.Fail(field, "truncated: needs " + std::to_string(n) + " bytes at offset " +
                           std::to_string(pos_) + ", " + std::to_string(remaining()) + " left");
    }
    const std::string_view out = bytes_.substr(pos_, n);
    pos_ += n;
    return out;
  }
  uint64_t Le(int n, const std::string& field) {
    const std::string_view b = Take(static_cast<size_t>(n), field);
    return LoadLe(reinterpret_cast<const unsigned char*>(b.data()), n);
  }
  uint32_t U8(const std::string& field) { return static_cast<uint32_t>(Le(1, field)); }
  uint32_t U32(const std::string& field) { return static_cast<uint32_t>(Le(4, field)); }
  uint64_t U64(const std::string& field) { return Le(8, field); }
  int64_t I64(const std::string& field) { return static_cast<int64_t>(Le(8, field)); }
  double F64(const std::string& field) {
    const double v = std::bit_cast<double>(Le(8, field));
    if (!std::isfinite(v)) ctx_.Fail(field, std::to_string(v), "must be finite");
    return v;
  }
  std::string String(const std::string& field, uint32_t limit) {
    const uint32_t n = U32(field + ".length");
    if (n > limit) {
      ctx_.Fail(field + ".length", std::to_string(n),
                "longer than the limit of " + std::to_string(limit) + " bytes");
    }
    return std::string(Take(n, field));
  }

 private:
  std::string_view bytes_;
  size_t pos_ = 0;
  const Context& ctx_;
};

struct TreeHead {
  int first_channel = 0;
  int channels = 1;
  uint64_t nodes = 0;
  uint64_t slots = 0;
  std::vector<double> level_step;
};

struct Head {
  GridShape shape;
  int channels = 1;
  ColourMode colour = ColourMode::kSeparate;
  std::array<std::array<double, kMaxChannels>, kMaxChannels> coded_from_input{};
  Patch patch;
  std::string units;
  std::vector<TreeHead> trees;
  EncodeStats stats;
};

Head DecodeHead(std::string_view raw, const Context& ctx) {
  ByteReader r(raw, ctx);
  Head h;
  static constexpr const char* kAxisNames[kNumAxes] = {"u", "v", "kappa", "lambda"};
  for (int a = 0; a < kNumAxes; ++a) {
    const std::string field = std::string("grid.log2_") + kAxisNames[a];
    const uint32_t log2 = r.U8(field);
    if (log2 > static_cast<uint32_t>(kMaxAxisLog2)) {
      ctx.Fail(field, std::to_string(log2), "above the limit of " + std::to_string(kMaxAxisLog2));
    }
    h.shape.size[a] = 1 << log2;
  }
  WithContext(ctx, [&] { ValidateGridShape(h.shape, "grid"); });
  const int64_t samples = h.shape.samples();

  h.channels = static_cast<int>(r.U8("channels"));
  if (h.channels < 1 || h.channels > kMaxChannels) {
    ctx.Fail("channels", std::to_string(h.channels),
             "must be 1 to " + std::to_string(kMaxChannels));
  }
  const uint32_t colour = r.U8("colour_mode");
  if (colour > static_cast<uint32_t>(ColourMode::kJointOpponent)) {
    ctx.Fail("colour_mode", std::to_string(colour), "unknown colour mode (0 to 3 are defined)");
  }
  h.colour = static_cast<ColourMode>(colour);
  if (IsOpponent(h.colour) && h.channels != 3) {
    ctx.Fail("colour_mode", ColourModeName(h.colour), "needs 3 channels, the file has " + std::to_string(h.channels));
  }
  for (int i = 0; i < kMaxChannels; ++i)
    for (int j = 0; j < kMaxChannels; ++j)
      h.coded_from_input[i][j] =
          r.F64("coded_from_input[" + std::to_string(i) + "][" + std::to_string(j) + "]");

  h.patch.name = r.String("patch.name", kWlfMaxNameBytes);
  static constexpr const char* kVectorNames[3] = {"patch.origin", "patch.tangent", "patch.normal"};
  Eigen::Vector3d* vectors[3] = {&h.patch.origin, &h.patch.tangent, &h.patch.normal};
  for (int v = 0; v < 3; ++v)
    for (int i = 0; i < 3; ++i)
      (*vectors[v])[i] = r.F64(std::string(kVectorNames[v]) + "[" + std::to_string(i) + "]");
  h.patch.width_m = r.F64("patch.width_m");
  h.patch.height_m = r.F64("patch.height_m");
  WithContext(ctx, [&] { ValidatePatch(h.patch, "patch"); });
  h.units = r.String("units", kWlfMaxUnitsBytes);

  const uint32_t n_trees = r.U32("tree_count");
  if (n_trees < 1 || n_trees > static_cast<uint32_t>(h.channels)) {
    ctx.Fail("tree_count", std::to_string(n_trees),
             "must be 1 to the channel count (" + std::to_string(h.channels) + ")");
  }
  const int levels = HaarLevels(h.shape).levels();
  int next_channel = 0;
  for (uint32_t t = 0; t < n_trees; ++t) {
    const std::string prefix = "tree[" + std::to_string(t) + "].";
    TreeHead tree;
    tree.first_channel = static_cast<int>(r.U8(prefix + "first_channel"));
    if (tree.first_channel != next_channel) {
      ctx.Fail(prefix + "first_channel", std::to_string(tree.first_channel),
               "must follow the previous tree's channels (" + std::to_string(next_channel) + ")");
    }
    tree.channels = static_cast<int>(r.U8(prefix + "channels"));
    if (tree.channels < 1 || next_channel + tree.channels > h.channels) {
      ctx.Fail(prefix + "channels", std::to_string(tree.channels),
               "trees must cover the " + std::to_string(h.channels) + " channels, each at least one");
    }
    next_channel += tree.channels;
    tree.nodes = r.U64(prefix + "nodes");
    if (tree.nodes < 1 || tree.nodes > static_cast<uint64_t>(samples)) {
      ctx.Fail(prefix + "nodes", std::to_string(tree.nodes),
               "must be 1 to the sample count (" + std::to_string(samples) + ")");
    }
    tree.slots = r.U64(prefix + "slots");
    if (tree.slots > static_cast<uint64_t>(samples)) {
      ctx.Fail(prefix + "slots", std::to_string(tree.slots),
               "more than the sample count (" + std::to_string(samples) + ")");
    }
    const uint32_t n_levels = r.U8(prefix + "levels");
    if (n_levels != static_cast<uint32_t>(levels)) {
      ctx.Fail(prefix + "levels", std::to_string(n_levels),
               "the grid " + h.shape.ToString() + " has " + std::to_string(levels) + " levels");
    }
    for (uint32_t l = 0; l < n_levels; ++l) {
      const std::string field = prefix + "level_step[" + std::to_string(l) + "]";
      const double step = r.F64(field);
      if (step < 0.0) ctx.Fail(field, std::to_string(step), "must be >= 0 (0 = float32)");
      tree.level_step.push_back(step);
    }
    h.trees.push_back(std::move(tree));
  }
  if (next_channel != h.channels) {
    ctx.Fail("tree_count", std::to_string(n_trees),
             "the trees cover " + std::to_string(next_channel) + " of " +
                 std::to_string(h.channels) + " channels");
  }
  const bool one_per_channel = h.trees.size() == static_cast<size_t>(h.channels);
  if (IsJoint(h.colour) ? h.trees.size() != 1 : !one_per_channel) {
    ctx.Fail("tree_count", std::to_string(n_trees),
             std::string("colour mode ") + ColourModeName(h.colour) +
                 (IsJoint(h.colour) ? " has one tree" : " has one tree per channel"));
  }

  EncodeStats& s = h.stats;
  const int64_t coefficients = samples * h.channels;
  s.coefficients = r.I64("stats.coefficients");
  if (s.coefficients != coefficients) {
    ctx.Fail("stats.coefficients", std::to_string(s.coefficients),
             "must be samples x channels (" + std::to_string(coefficients) + ")");
  }
  uint64_t total_nodes = 0;
  for (const TreeHead& t : h.trees) total_nodes += t.nodes;
  const std::pair<int64_t*, const char*> counts[] = {
      {&s.nonzero_coefficients, "stats.nonzero_coefficients"},
      {&s.kept_coefficients, "stats.kept_coefficients"}};
  for (const auto& [value, name] : counts) {
    *value = r.I64(name);
    if (*value < 0 || *value > coefficients) {
      ctx.Fail(name, std::to_string(*value), "must be 0 to " + std::to_string(coefficients));
    }
  }
  s.nodes = r.I64("stats.nodes");
  if (s.nodes != static_cast<int64_t>(total_nodes)) {
    ctx.Fail("stats.nodes", std::to_string(s.nodes),
             "must be the trees' node count (" + std::to_string(total_nodes) + ")");
  }
  const std::pair<double*, const char*> rms[] = {
      {&s.data_rms, "stats.data_rms"},
      {&s.threshold_rms, "stats.threshold_rms"},
      {&s.quantization_rms, "stats.quantization_rms"},
      {&s.predicted_rms, "stats.predicted_rms"},
      {&s.predicted_relative_rms, "stats.predicted_relative_rms"}};
  for (const auto& [value, name] : rms) {
    *value = r.F64(name);
    if (*value < 0.0) ctx.Fail(name, std::to_string(*value), "must be >= 0");
  }
  if (r.remaining() != 0) {
    ctx.Fail("", std::to_string(r.remaining()) + " bytes", "unread bytes after the last field");
  }
  return h;
}

struct Section {
  Tag tag{};
  uint32_t flags = 0;
  std::string raw;
};

// Reads the next section header and its stored bytes, checks them, and
// returns the raw bytes. `max_raw` is the largest raw size the HEAD allows
// for the section the reader expects next.
class SectionReader {
 public:
  SectionReader(std::string_view bytes, const std::string& file) : bytes_(bytes), file_(file) {}

  size_t position() const { return pos_; }
  size_t remaining() const { return bytes_.size() - pos_; }

  // The 4-byte tag of the next section, or a truncation error.
  Tag PeekTag(uint32_t index) const {
    Context ctx{file_, "section " + std::to_string(index)};
    if (remaining() < kSectionHeaderBytes) {
      if (remaining() >= 4) ctx.section = TagName(bytes_.substr(pos_, 4));
      ctx.Fail("header", "truncated: a section header is " + std::to_string(kSectionHeaderBytes) +
                             " bytes, " + std::to_string(remaining()) + " left");
    }
    Tag tag;
    std::memcpy(tag.data(), bytes_.data() + pos_, 4);
    return tag;
  }

  // With `decode` false (a skipped optional section) the bytes are checked
  // against their checksum but not decompressed.
  Section Read(uint32_t index, uint64_t max_raw, bool decode = true) {
    Section s;
    s.tag = PeekTag(index);
    Context ctx{file_, TagName(s.tag)};
    ByteReader r(bytes_.substr(pos_), ctx);
    r.Take(4, "tag");
    s.flags = r.U32("flags");
    const uint64_t stored_size = r.U64("stored_size");
    const uint64_t raw_size = r.U64("raw_size");
    const uint64_t checksum = r.U64("xxh64");
    if (s.flags & ~kKnownFlags) {
      ctx.Fail("flags", std::to_string(s.flags), "unknown flag bits (only bits 0 and 1 are defined)");
    }
    if (stored_size > r.remaining()) {
      ctx.Fail("stored_size", std::to_string(stored_size),
               "larger than the rest of the file (" + std::to_string(r.remaining()) + " bytes)");
    }
    const bool zstd = (s.flags & kWlfFlagZstd) != 0;
    if (raw_size > max_raw) {
      ctx.Fail("raw_size", std::to_string(raw_size),
               "above the limit of " + std::to_string(max_raw) + " bytes for this section");
    }
    if (zstd && raw_size / kWlfMaxZstdExpansion > stored_size) {
      ctx.Fail("raw_size", std::to_string(raw_size),
               "more than zstd can expand " + std::to_string(stored_size) + " stored bytes to");
    }
    if (!zstd && raw_size != stored_size) {
      ctx.Fail("raw_size", std::to_string(raw_size),
               "must equal stored_size (" + std::to_string(stored_size) + ") without compression");
    }
    const std::string_view stored = r.Take(static_cast<size_t>(stored_size), "stored bytes");
    if (XXH64(stored.data(), stored.size(), 0) != checksum) {
      ctx.Fail("xxh64", "the stored bytes do not match their checksum (corrupt file)");
    }
    pos_ += r.position();

    if (!decode) return s;
    if (!zstd) {
      s.raw.assign(stored);
      return s;
    }
#ifdef NFP_WLF_NO_ZSTD
    ctx.Fail("flags", "a zstd section, which this build (without zstd) cannot read: the viewer sends uncompressed sections");
#else
    const unsigned long long content = ZSTD_getFrameContentSize(stored.data(), stored.size());
    if (content == ZSTD_CONTENTSIZE_ERROR) ctx.Fail("stored bytes", "not a zstd frame");
    if (content == ZSTD_CONTENTSIZE_UNKNOWN) {
      ctx.Fail("stored bytes", "the zstd frame does not declare its size");
    }
    if (content != raw_size) {
      ctx.Fail("raw_size", std::to_string(raw_size),
               "the zstd frame declares " + std::to_string(content) + " bytes");
    }
    const size_t frame = ZSTD_findFrameCompressedSize(stored.data(), stored.size());
    if (ZSTD_isError(frame) || frame != stored.size()) {
      ctx.Fail("stored bytes", "must be exactly one zstd frame");
    }
    s.raw.resize(static_cast<size_t>(raw_size));
    const size_t n = ZSTD_decompress(s.raw.data(), s.raw.size(), stored.data(), stored.size());
    if (ZSTD_isError(n)) ctx.Fail("stored bytes", std::string("zstd: ") + ZSTD_getErrorName(n));
    if (n != raw_size) {
      ctx.Fail("stored bytes", "zstd produced " + std::to_string(n) + " bytes, the header says " +
                                   std::to_string(raw_size));
    }
    return s;
#endif
  }

 private:
  std::string_view bytes_;
  size_t pos_ = 0;
  const std::string& file_;
};

struct Topology {
  std::vector<uint16_t> value_masks;
  std::vector<uint16_t> child_masks;
};

Topology DecodeTopo(const std::string& raw, const TreeHead& head, const Context& ctx) {
  // Validated against the HEAD before this: 2 * nodes <= raw.size() <= 4 * nodes.
  if (raw.size() % 2 != 0 || raw.size() < 2 * head.nodes) {
    ctx.Fail("raw_size", std::to_string(raw.size()),
             "must be 2 bytes per node (" + std::to_string(head.nodes) +
                 ") plus 2 per inner node");
  }
  const auto* p = reinterpret_cast<const unsigned char*>(raw.data());
  Topology t;
  t.value_masks.resize(head.nodes);
  for (size_t i = 0; i < head.nodes; ++i) t.value_masks[i] = static_cast<uint16_t>(LoadLe(p + 2 * i, 2));
  const size_t inner = raw.size() / 2 - head.nodes;
  t.child_masks.resize(inner);
  for (size_t i = 0; i < inner; ++i) {
    t.child_masks[i] = static_cast<uint16_t>(LoadLe(p + 2 * (head.nodes + i), 2));
  }
  uint64_t slots = 0;
  for (uint16_t m : t.value_masks) slots += static_cast<unsigned>(std::popcount(m));
  if (slots != head.slots) {
    ctx.Fail("value_masks", std::to_string(slots) + " slots",
             "the HEAD declares " + std::to_string(head.slots));
  }
  return t;
}

std::vector<float> DecodeVals(const std::string& raw, const CoefficientTree& shape_tree,
                              const TreeHead& head, const Context& ctx) {
  const int channels = head.channels;
  uint64_t quantized = 0, floats = 0;
  for (size_t node = 0; node < shape_tree.nodes(); ++node) {
    const uint64_t n = static_cast<uint64_t>(std::popcount(shape_tree.value_mask(node))) * channels;
    (head.level_step[shape_tree.node_level(node)] > 0.0 ? quantized : floats) += n;
  }
  if (raw.empty()) ctx.Fail("width", "missing: the section is empty");
  const auto* p = reinterpret_cast<const unsigned char*>(raw.data());
  const int width = p[0];
  if (width < 1 || width > 4) ctx.Fail("width", std::to_string(width), "must be 1 to 4 bytes");
  const uint64_t expected = 1 + quantized * width + floats * 4;
  if (raw.size() != expected) {
    ctx.Fail("raw_size", std::to_string(raw.size()),
             "the masks and steps need " + std::to_string(expected) + " bytes (width " +
                 std::to_string(width) + ")");
  }
  const unsigned char* qplanes = p + 1;
  const unsigned char* fplanes = qplanes + quantized * width;
  std::vector<float> values(shape_tree.slots() * channels);
  size_t qi = 0, fi = 0;
  for (size_t node = 0; node < shape_tree.nodes(); ++node) {
    const int level = shape_tree.node_level(node);
    const double step = head.level_step[level];
    const size_t first = shape_tree.first_value(node);
    const size_t count = static_cast<size_t>(std::popcount(shape_tree.value_mask(node)));
    for (size_t k = first * channels; k < (first + count) * channels; ++k) {
      if (step > 0.0) {
        uint64_t z = 0;
        for (int b = 0; b < width; ++b) z |= uint64_t{qplanes[b * quantized + qi]} << (8 * b);
        ++qi;
        const double v = static_cast<double>(UnZigZag(z)) * step;
        if (!(std::fabs(v) <= std::numeric_limits<float>::max())) {
          ctx.Fail("values", std::to_string(v), "a quantized coefficient overflows float");
        }
        values[k] = static_cast<float>(v);
      } else {
        uint32_t bits = 0;
        for (int b = 0; b < 4; ++b) bits |= uint32_t{fplanes[b * floats + fi]} << (8 * b);
        ++fi;
        values[k] = std::bit_cast<float>(bits);
        if (!std::isfinite(values[k])) ctx.Fail("values", "a coefficient is NaN or Inf");
      }
    }
  }
  return values;
}

}  // namespace

std::string SerializeWlf(const CompressedLightField& field, int zstd_level) {
  if (zstd_level < 0 || zstd_level > kMaxZstdLevel) {
    throw Error({.field = "zstd_level", .value = std::to_string(zstd_level),
                 .rule = "must be 1 to " + std::to_string(kMaxZstdLevel) + ", or 0 (no compression)"});
  }
  const bool zstd = zstd_level > 0;
  NFP_CHECK_EQ(field.trees().size(), field.quantization().size());
  ByteWriter file;
  file.Bytes(std::string_view(kMagic, sizeof(kMagic)));
  file.U32(kWlfVersion);
  file.U32(1 + 2 * field.trees().size());
  // HEAD stays raw: it is small, and readable in a hex dump.
  AppendSection(file, kTagHead, EncodeHead(field), /*zstd=*/false, zstd_level);
  for (size_t t = 0; t < field.trees().size(); ++t) {
    const CoefficientTree& tree = field.trees()[t];
    AppendSection(file, kTagTopo, EncodeTopo(tree), zstd, zstd_level);
    AppendSection(file, kTagVals, EncodeVals(tree, field.quantization()[t].level_step), zstd, zstd_level);
  }
  return std::move(file.str());
}

CompressedLightField ParseWlf(std::string_view bytes, const std::string& source) {
  Context pre{source, "preamble"};
  if (bytes.size() < sizeof(kMagic) || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
    pre.Fail("magic", "not a .wlf file (the first 8 bytes are not \\x89WLF\\r\\n\\x1a\\n)");
  }
  ByteReader pr(bytes.substr(sizeof(kMagic)), pre);
  const uint32_t version = pr.U32("version");
  if (version == 0) pre.Fail("version", "0", "format version 0 does not exist");
  if (version > kWlfVersion) {
    pre.Fail("version", std::to_string(version),
             "written by a newer nearfield (format version " + std::to_string(version) +
                 ", this reader knows " + std::to_string(kWlfVersion) + ")");
  }
  const uint32_t n_sections = pr.U32("section_count");
  if (n_sections < 3 || n_sections > kWlfMaxSections) {
    pre.Fail("section_count", std::to_string(n_sections),
             "must be 3 to " + std::to_string(kWlfMaxSections));
  }

  SectionReader sections(bytes.substr(sizeof(kMagic) + 8), source);
  uint32_t index = 0;
  auto next_required = [&](const Tag& want, uint64_t max_raw, const std::string& what) {
    while (true) {
      if (index >= n_sections) {
        Context{source, TagName(want)}.Fail(
            "section_count", std::to_string(n_sections), "the file ends before " + what);
      }
      const Tag tag = sections.PeekTag(index);
      const bool known = tag == kTagHead || tag == kTagTopo || tag == kTagVals;
      if (!known) {
        // Optional sections of later writers are skipped (checked all the same).
        Section s = sections.Read(index++, kWlfMaxFileBytes, /*decode=*/false);
        if (!(s.flags & kWlfFlagOptional)) {
          Context{source, TagName(tag)}.Fail("tag", "unknown section, and not marked optional");
        }
        continue;
      }
      if (tag != want) {
        Context{source, TagName(tag)}.Fail("tag", "expected " + what);
      }
      Section s = sections.Read(index++, max_raw);
      if (s.flags & kWlfFlagOptional) {
        Context{source, TagName(tag)}.Fail("flags", std::to_string(s.flags),
                                           "a required section cannot be marked optional");
      }
      return s;
    }
  };

  const Section head_section = next_required(kTagHead, kWlfMaxHeadBytes, "the HEAD section");
  const Context head_ctx{source, "HEAD"};
  const Head head = DecodeHead(head_section.raw, head_ctx);

  std::vector<CoefficientTree> trees;
  std::vector<TreeQuantization> quantization;
  for (size_t t = 0; t < head.trees.size(); ++t) {
    const TreeHead& th = head.trees[t];
    const std::string which = " of tree " + std::to_string(t);
    const Section topo = next_required(kTagTopo, 4 * th.nodes, "the TOPO section" + which);
    const Context topo_ctx{source, "TOPO"};
    Topology topology = DecodeTopo(topo.raw, th, topo_ctx);
    // A first build with zero values validates the topology and gives each
    // slot's level, which the VALS layout depends on.
    const CoefficientTree shape_tree = WithContext(topo_ctx, [&] {
      return CoefficientTree::FromMasks(head.shape, th.channels, topology.value_masks,
                                        topology.child_masks,
                                        std::vector<float>(th.slots * th.channels, 0.0f), "TOPO");
    });

    const Section vals =
        next_required(kTagVals, th.slots * th.channels * 4 + 1, "the VALS section" + which);
    const Context vals_ctx{source, "VALS"};
    std::vector<float> values = DecodeVals(vals.raw, shape_tree, th, vals_ctx);
    trees.push_back(WithContext(vals_ctx, [&] {
      return CoefficientTree::FromMasks(head.shape, th.channels, std::move(topology.value_masks),
                                        topology.child_masks, std::move(values), "VALS");
    }));
    quantization.push_back({th.level_step});
  }
  // Only optional sections may follow the last tree.
  while (index < n_sections) {
    const Tag tag = sections.PeekTag(index);
    const Section s = sections.Read(index++, kWlfMaxFileBytes, /*decode=*/false);
    if (!(s.flags & kWlfFlagOptional)) {
      Context{source, TagName(tag)}.Fail("tag", "a required section after the last tree");
    }
  }
  if (sections.remaining() != 0) {
    Context{source, "end of file"}.Fail("", std::to_string(sections.remaining()) + " bytes",
                                        "trailing bytes after the last section");
  }

  EncodeStats stats = head.stats;
  stats.file_bytes = bytes.size();
  CompressedLightField field = WithContext(head_ctx, [&] {
    return CompressedLightField::FromParts(head.shape, head.channels, head.colour, head.patch,
                                           head.units, std::move(trees), std::move(quantization),
                                           stats, "HEAD");
  });
  for (int i = 0; i < kMaxChannels; ++i) {
    for (int j = 0; j < kMaxChannels; ++j) {
      const double stored = head.coded_from_input[i][j];
      const double expected = field.coded_from_input()[i][j];
      if (!(std::fabs(stored - expected) <= kBasisTolerance)) {
        head_ctx.Fail("coded_from_input[" + std::to_string(i) + "][" + std::to_string(j) + "]",
                      std::to_string(stored),
                      "differs from the colour basis of this mode (" + std::to_string(expected) +
                          ")");
      }
    }
  }
  return field;
}

uint64_t WriteWlf(const std::filesystem::path& path, const CompressedLightField& field,
                  int zstd_level) {
  const std::string bytes = SerializeWlf(field, zstd_level);
  WriteFileAtomic(path, bytes);
  return bytes.size();
}

CompressedLightField ReadWlf(const std::filesystem::path& path) {
  const std::string bytes = ReadFile(path, kWlfMaxFileBytes);
  return ParseWlf(bytes, path.string());
}

}  // namespace nfp::codec
