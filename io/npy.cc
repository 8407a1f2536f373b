#include "nfp/io/npy.h"

#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <optional>

#include "nfp/core/error.h"
#include "nfp/core/file_io.h"

namespace nfp::io {
namespace {

// Data are copied byte for byte into floats; a big-endian host would need a swap.
static_assert(std::endian::native == std::endian::little, "the .npy code assumes a little-endian host");
static_assert(sizeof(float) == 4 && std::numeric_limits<float>::is_iec559);
static_assert(sizeof(double) == 8 && std::numeric_limits<double>::is_iec559);

constexpr std::string_view kMagic("\x93NUMPY", 6);
// The fixed prefix before the header: magic, version, then a 2-byte (1.0) or
// 4-byte (2.0, 3.0) header length.
constexpr size_t kVersionOffset = 6;
constexpr size_t kLengthOffset = 8;
// numpy.lib.format.ARRAY_ALIGN: the data start on a multiple of this.
constexpr size_t kArrayAlign = 64;
// numpy.lib.format.GROWTH_AXIS_MAX_DIGITS: NumPy leaves room for the first
// axis to grow to this many digits so the header can be rewritten in place.
constexpr size_t kGrowthAxisMaxDigits = 21;
// NumPy 1.x's NPY_MAXDIMS; a sane bound on the shape tuple.
constexpr size_t kMaxDims = 32;

enum class Dtype { kFloat32, kFloat64 };

int64_t ItemBytes(Dtype dtype) { return dtype == Dtype::kFloat32 ? 4 : 8; }

struct Header {
  Dtype dtype = Dtype::kFloat32;
  std::vector<int64_t> shape;
  int64_t elements = 1;
  uint64_t data_offset = 0;  // bytes before the data
};

[[noreturn]] void Fail(const std::string& file, const std::string& field, const std::string& rule,
                       const std::string& value = "") {
  throw Error({.file = file, .field = field, .value = value, .rule = rule});
}

std::string ShapeText(std::span<const int64_t> shape) {
  std::string out = "(";
  for (size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) out += ", ";
    out += std::to_string(shape[i]);
  }
  if (shape.size() == 1) out += ",";
  return out + ")";
}

// A strict parser of the header's Python dict literal. It accepts exactly the
// three keys NEP 1 defines, each once, with string, bool and tuple-of-int
// values, and nothing but whitespace after the closing brace.
class HeaderParser {
 public:
  HeaderParser(std::string_view text, const std::string& file) : text_(text), file_(file) {}

  void Parse(Header* header) {
    std::optional<std::string> descr;
    std::optional<bool> fortran_order;
    std::optional<std::vector<int64_t>> shape;
    SkipSpace();
    Expect('{', "the header must be a dict literal starting with '{'");
    SkipSpace();
    while (!AtEnd() && Peek() != '}') {
      const size_t key_at = pos_;
      const std::string key = ParseString("header");
      SkipSpace();
      Expect(':', "expected ':' after key '" + key + "'");
      SkipSpace();
      auto duplicate = [&] { Malformed(key, "key appears twice", key_at); };
      if (key == "descr") {
        if (descr) duplicate();
        descr = ParseString("descr");
      } else if (key == "fortran_order") {
        if (fortran_order) duplicate();
        fortran_order = ParseBool("fortran_order");
      } else if (key == "shape") {
        if (shape) duplicate();
        shape = ParseShape();
      } else {
        Fail(file_, key, "unknown header key; expected 'descr', 'fortran_order' and 'shape'");
      }
      SkipSpace();
      if (AtEnd() || Peek() != ',') break;
      ++pos_;
      SkipSpace();
    }
    Expect('}', "expected ',' or '}' after a dict entry");
    SkipSpace();
    if (!AtEnd()) Malformed("header", "only spaces and '\\n' may follow the closing '}'", pos_);
    if (!descr) Fail(file_, "descr", "missing from the header");
    if (!fortran_order) Fail(file_, "fortran_order", "missing from the header");
    if (!shape) Fail(file_, "shape", "missing from the header");

    if (*descr == "<f4") {
      header->dtype = Dtype::kFloat32;
    } else if (*descr == "<f8") {
      header->dtype = Dtype::kFloat64;
    } else if (*descr == ">f4" || *descr == ">f8") {
      Fail(file_, "descr", "big-endian data are not supported; save a.astype('<f4')", "'" + *descr + "'");
    } else {
      Fail(file_, "descr", "unsupported dtype; expected '<f4' (float32) or '<f8' (float64)",
           "'" + *descr + "'");
    }
    if (*fortran_order) {
      Fail(file_, "fortran_order", "Fortran order is not supported; save np.ascontiguousarray(a)",
           "True");
    }
    header->shape = std::move(*shape);
  }

 private:
  bool AtEnd() const { return pos_ >= text_.size(); }
  char Peek() const { return text_[pos_]; }

  [[noreturn]] void Malformed(const std::string& field, const std::string& rule, size_t at) const {
    Fail(file_, field, "malformed header at byte " + std::to_string(at) + " of the dict: " + rule);
  }

  void SkipSpace() {
    while (!AtEnd() && (Peek() == ' ' || Peek() == '\n' || Peek() == '\t' || Peek() == '\r')) ++pos_;
  }

  void Expect(char c, const std::string& rule, const std::string& field = "header") {
    if (AtEnd() || Peek() != c) Malformed(field, rule, pos_);
    ++pos_;
  }

  // A quoted string without escapes, in single or double quotes, printable ASCII.
  std::string ParseString(const std::string& field) {
    if (AtEnd() || (Peek() != '\'' && Peek() != '"')) Malformed(field, "expected a quoted string", pos_);
    const char quote = text_[pos_++];
    const size_t begin = pos_;
    while (!AtEnd() && Peek() != quote) {
      const unsigned char c = static_cast<unsigned char>(Peek());
      if (c == '\\' || c < 0x20 || c > 0x7e) Malformed(field, "unsupported character in a string", pos_);
      ++pos_;
    }
    if (AtEnd()) Malformed(field, "unterminated string", begin - 1);
    return std::string(text_.substr(begin, pos_++ - begin));
  }

  bool ParseBool(const std::string& field) {
    for (const auto& [word, value] : {std::pair{std::string_view("True"), true},
                                      std::pair{std::string_view("False"), false}}) {
      if (text_.substr(pos_, word.size()) == word) {
        pos_ += word.size();
        if (!AtEnd() && std::isalnum(static_cast<unsigned char>(Peek()))) break;
        return value;
      }
    }
    Malformed(field, "expected True or False", pos_);
  }

  int64_t ParseDim() {
    const size_t begin = pos_;
    if (!AtEnd() && Peek() == '-') {
      ++pos_;
      while (!AtEnd() && std::isdigit(static_cast<unsigned char>(Peek()))) ++pos_;
      Fail(file_, "shape", "dimensions must not be negative",
           std::string(text_.substr(begin, pos_ - begin)));
    }
    if (AtEnd() || !std::isdigit(static_cast<unsigned char>(Peek()))) {
      Malformed("shape", "expected a non-negative integer", pos_);
    }
    int64_t value = 0;
    bool overflow = false;
    while (!AtEnd() && std::isdigit(static_cast<unsigned char>(Peek()))) {
      const int digit = Peek() - '0';
      if (value > (std::numeric_limits<int64_t>::max() - digit) / 10) overflow = true;
      if (!overflow) value = value * 10 + digit;
      ++pos_;
    }
    const std::string digits(text_.substr(begin, pos_ - begin));
    if (overflow) Fail(file_, "shape", "dimension does not fit in 64 bits", digits);
    if (digits.size() > 1 && digits[0] == '0') Malformed("shape", "leading zero in an integer", begin);
    return value;
  }

  std::vector<int64_t> ParseShape() {
    Expect('(', "shape must be a tuple, as in (2, 3) or (3,)", "shape");
    std::vector<int64_t> dims;
    bool trailing_comma = false;
    SkipSpace();
    while (!AtEnd() && Peek() != ')') {
      if (dims.size() == kMaxDims) {
        Fail(file_, "shape", "more than " + std::to_string(kMaxDims) + " dimensions");
      }
      dims.push_back(ParseDim());
      SkipSpace();
      trailing_comma = !AtEnd() && Peek() == ',';
      if (!trailing_comma) break;
      ++pos_;
      SkipSpace();
    }
    Expect(')', "expected ',' or ')' in the shape tuple", "shape");
    if (dims.size() == 1 && !trailing_comma) {
      Malformed("shape", "a one-element tuple needs a trailing comma, as in (3,)", pos_ - 1);
    }
    return dims;
  }

  std::string_view text_;
  const std::string& file_;
  size_t pos_ = 0;
};

uint32_t LoadLittle(std::string_view bytes, size_t offset, size_t width) {
  uint32_t value = 0;
  for (size_t i = 0; i < width; ++i) {
    value |= uint32_t{static_cast<unsigned char>(bytes[offset + i])} << (8 * i);
  }
  return value;
}

// Parses everything before the data and checks the declared data size against
// `file_bytes`, the size of the whole file. `prefix` holds the file's first
// bytes: all of them, or at least the fixed prefix and the longest header.
Header ParseHeader(std::string_view prefix, uint64_t file_bytes, const std::string& file) {
  if (prefix.size() < kMagic.size() || prefix.substr(0, kMagic.size()) != kMagic) {
    Fail(file, "magic", "not a .npy file: it must start with \"\\x93NUMPY\"");
  }
  if (prefix.size() < kLengthOffset) Fail(file, "version", "truncated before the format version");
  const int major = static_cast<unsigned char>(prefix[kVersionOffset]);
  const int minor = static_cast<unsigned char>(prefix[kVersionOffset + 1]);
  if (minor != 0 || major < 1 || major > 3) {
    Fail(file, "version", "unsupported .npy format version; expected 1.0, 2.0 or 3.0",
         std::to_string(major) + "." + std::to_string(minor));
  }
  const size_t length_bytes = major == 1 ? 2 : 4;
  const size_t header_begin = kLengthOffset + length_bytes;
  if (prefix.size() < header_begin) Fail(file, "header_len", "truncated before the header length");
  const uint32_t header_len = LoadLittle(prefix, kLengthOffset, length_bytes);
  if (header_len > kMaxNpyHeaderBytes) {
    Fail(file, "header_len", "header longer than " + std::to_string(kMaxNpyHeaderBytes) + " bytes",
         std::to_string(header_len));
  }
  if (prefix.size() < header_begin + header_len) {
    Fail(file, "header_len",
         "truncated: the header needs " + std::to_string(header_len) + " bytes after byte " +
             std::to_string(header_begin) + " but the file has " + std::to_string(file_bytes) +
             " bytes in all",
         std::to_string(header_len));
  }
  Header header;
  HeaderParser(prefix.substr(header_begin, header_len), file).Parse(&header);
  header.data_offset = header_begin + header_len;

  int64_t elements = 1;
  for (const int64_t dim : header.shape) {
    if (__builtin_mul_overflow(elements, dim, &elements)) {
      Fail(file, "shape", "the element count overflows 64 bits", ShapeText(header.shape));
    }
  }
  int64_t data_bytes = 0;
  if (__builtin_mul_overflow(elements, ItemBytes(header.dtype), &data_bytes)) {
    Fail(file, "shape", "the data size overflows 64 bits", ShapeText(header.shape));
  }
  const uint64_t present = file_bytes - header.data_offset;
  if (static_cast<uint64_t>(data_bytes) != present) {
    Fail(file, "shape",
         std::string(static_cast<uint64_t>(data_bytes) > present ? "truncated" : "trailing bytes") +
             ": the shape declares " + std::to_string(data_bytes) + " bytes of data (" +
             std::to_string(elements) + " elements of " + std::to_string(ItemBytes(header.dtype)) +
             " bytes) but the file holds " + std::to_string(present) + " bytes after the header",
         ShapeText(header.shape));
  }
  if (elements > (int64_t{1} << kMaxNpyElementsLog2)) {
    Fail(file, "shape", "more than 2^" + std::to_string(kMaxNpyElementsLog2) + " elements",
         ShapeText(header.shape));
  }
  header.elements = elements;
  return header;
}

// A double outside float's range has no defined conversion; saturate to +-Inf.
float ToFloat(double x) {
  constexpr double kMax = std::numeric_limits<float>::max();
  if (x > kMax) return std::numeric_limits<float>::infinity();
  if (x < -kMax) return -std::numeric_limits<float>::infinity();
  return static_cast<float>(x);
}

void DecodeFloat64(const char* bytes, size_t count, float* out) {
  for (size_t i = 0; i < count; ++i) {
    double x;
    std::memcpy(&x, bytes + 8 * i, sizeof x);
    out[i] = ToFloat(x);
  }
}

using ShapeCheck = std::function<void(const Header&)>;

NpyArray ReadNpyChecked(const std::filesystem::path& path, uint64_t max_bytes,
                        const ShapeCheck& check) {
  const std::string file = path.string();
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) Fail(file, "", "cannot open for reading");
  const std::streamoff size = in.tellg();
  if (size < 0) Fail(file, "", "cannot determine the file size");
  const uint64_t file_bytes = static_cast<uint64_t>(size);
  if (file_bytes > max_bytes) {
    Fail(file, "", "larger than the limit of " + std::to_string(max_bytes) + " bytes",
         std::to_string(file_bytes) + " bytes");
  }
  std::string prefix(std::min<uint64_t>(file_bytes, kLengthOffset + 4 + kMaxNpyHeaderBytes), '\0');
  in.seekg(0);
  if (!in.read(prefix.data(), static_cast<std::streamsize>(prefix.size()))) {
    Fail(file, "", "read failed");
  }
  const Header header = ParseHeader(prefix, file_bytes, file);
  if (check) check(header);

  // The data size now matches the file's, so this allocates no more than the file holds.
  NpyArray array{header.shape, std::vector<float>(static_cast<size_t>(header.elements))};
  in.seekg(static_cast<std::streamoff>(header.data_offset));
  if (header.dtype == Dtype::kFloat32) {
    if (!in.read(reinterpret_cast<char*>(array.data.data()),
                 static_cast<std::streamsize>(array.data.size() * sizeof(float)))) {
      Fail(file, "", "read failed (did the file change while it was read?)");
    }
  } else {
    constexpr size_t kChunk = size_t{1} << 16;  // doubles per read; bounds the scratch buffer
    std::vector<char> scratch(kChunk * sizeof(double));
    for (size_t done = 0; done < array.data.size();) {
      const size_t n = std::min(kChunk, array.data.size() - done);
      if (!in.read(scratch.data(), static_cast<std::streamsize>(n * sizeof(double)))) {
        Fail(file, "", "read failed (did the file change while it was read?)");
      }
      DecodeFloat64(scratch.data(), n, array.data.data() + done);
      done += n;
    }
  }
  return array;
}

}  // namespace

NpyArray ReadNpy(const std::filesystem::path& path, uint64_t max_bytes) {
  return ReadNpyChecked(path, max_bytes, nullptr);
}

NpyArray ParseNpy(std::string_view bytes, const std::string& name) {
  const Header header = ParseHeader(bytes, bytes.size(), name);
  NpyArray array{header.shape, std::vector<float>(static_cast<size_t>(header.elements))};
  const char* data = bytes.data() + header.data_offset;
  if (array.data.empty()) {
    // A shape with a zero axis: nothing to copy (memcpy from or to the null
    // pointer of an empty vector is undefined even for zero bytes).
  } else if (header.dtype == Dtype::kFloat32) {
    std::memcpy(array.data.data(), data, array.data.size() * sizeof(float));
  } else {
    DecodeFloat64(data, array.data.size(), array.data.data());
  }
  return array;
}

void WriteNpy(const std::filesystem::path& path, std::span<const int64_t> shape,
              std::span<const float> data) {
  int64_t elements = 1;
  for (const int64_t dim : shape) {
    if (dim < 0 || __builtin_mul_overflow(elements, dim, &elements)) {
      Fail(path.string(), "shape", "dimensions must be non-negative with a product that fits in 64 bits",
           ShapeText(shape));
    }
  }
  if (static_cast<uint64_t>(elements) != data.size()) {
    Fail(path.string(), "shape",
         "the shape has " + std::to_string(elements) + " elements but the data " +
             std::to_string(data.size()),
         ShapeText(shape));
  }
  // NumPy's own layout (numpy.lib.format._write_array_header), so files
  // compare byte for byte with np.save's.
  std::string dict = "{'descr': '<f4', 'fortran_order': False, 'shape': " + ShapeText(shape) + ", }";
  if (!shape.empty()) dict.append(kGrowthAxisMaxDigits - std::to_string(shape[0]).size(), ' ');
  const size_t unpadded = kLengthOffset + 2 + dict.size() + 1;  // + the final '\n'
  dict.append(kArrayAlign - unpadded % kArrayAlign, ' ');
  dict += '\n';
  NFP_CHECK_LE(dict.size(), size_t{0xffff});  // a version 1.0 length field holds it

  std::string bytes(kMagic);
  bytes += '\x01';
  bytes += '\x00';
  bytes += static_cast<char>(dict.size() & 0xff);
  bytes += static_cast<char>(dict.size() >> 8);
  bytes += dict;
  const size_t data_begin = bytes.size();
  bytes.resize(data_begin + data.size_bytes());
  if (!data.empty()) std::memcpy(bytes.data() + data_begin, data.data(), data.size_bytes());
  WriteFileAtomic(path, bytes);
}

LightField ReadLightFieldNpy(const std::filesystem::path& path) {
  const std::string file = path.string();
  GridShape grid;
  int channels = 1;
  auto check = [&](const Header& header) {
    const auto& s = header.shape;
    if (s.size() != 4 && s.size() != 5) {
      Fail(file, "shape", "a light field has shape (Nl, Nk, Nv, Nu) or (Nl, Nk, Nv, Nu, C)",
           ShapeText(s));
    }
    if (s.size() == 5) {
      if (s[4] < 1 || s[4] > kMaxChannels) {
        Fail(file, "shape", "the channel count C (last axis) must be in [1, " +
                                std::to_string(kMaxChannels) + "]", ShapeText(s));
      }
      channels = static_cast<int>(s[4]);
    }
    static constexpr const char* kAxisNames[] = {"nu", "nv", "nk", "nl"};
    for (int a = 0; a < kNumAxes; ++a) {
      const int64_t n = s[3 - a];  // the file's axes run (Nl, Nk, Nv, Nu)
      if (n < 1 || n > (int64_t{1} << kMaxAxisLog2)) {
        Fail(file, std::string("shape.") + kAxisNames[a],
             "must be a power of two in [1, " + std::to_string(1 << kMaxAxisLog2) + "]",
             std::to_string(n));
      }
      grid.size[a] = static_cast<int>(n);
    }
    try {
      ValidateGridShape(grid, "shape");
    } catch (const Error& e) {
      ErrorInfo info = e.info();
      info.file = file;
      throw Error(std::move(info));
    }
  };
  NpyArray array = ReadNpyChecked(path, kMaxNpyFileBytes, check);

  LightField field(grid, channels);
  if (channels == 1) {
    field.data() = std::move(array.data);
  } else {
    const size_t n = static_cast<size_t>(grid.samples());
    for (int c = 0; c < channels; ++c) {
      float* plane = field.channel(c).data();
      for (size_t i = 0; i < n; ++i) plane[i] = array.data[i * channels + c];
    }
  }
  field.CheckFinite(file);
  return field;
}

void WriteLightFieldNpy(const std::filesystem::path& path, const LightField& field) {
  const GridShape& g = field.shape();
  const int channels = field.channels();
  NFP_CHECK(channels >= 1 && channels <= kMaxChannels);
  std::vector<int64_t> shape = {g.nl(), g.nk(), g.nv(), g.nu()};
  if (channels == 1) {
    WriteNpy(path, shape, field.data());
    return;
  }
  shape.push_back(channels);
  const size_t n = static_cast<size_t>(g.samples());
  std::vector<float> interleaved(field.data().size());
  for (int c = 0; c < channels; ++c) {
    const std::span<const float> plane = field.channel(c);
    for (size_t i = 0; i < n; ++i) interleaved[i * channels + c] = plane[i];
  }
  WriteNpy(path, shape, interleaved);
}

}  // namespace nfp::io
