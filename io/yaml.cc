#include "nfp/io/yaml.h"

#include <charconv>
#include <cmath>
#include <limits>

#include "nfp/core/error.h"
#include "nfp/core/file_io.h"

namespace nfp::io {
namespace {

void CheckFlowDepth(const std::string& text, const std::string& name) {
  int depth = 0, line = 1;
  for (char c : text) {
    if (c == '\n') ++line;
    if (c == '[' || c == '{') {
      if (++depth > kMaxYamlFlowDepth) {
        throw Error({.file = name, .line = line,
                     .rule = "nested deeper than " + std::to_string(kMaxYamlFlowDepth) + " levels"});
      }
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
}

// True if `s` is well-formed UTF-8 (RFC 3629: no overlong forms, no
// surrogates, nothing above U+10FFFF). YAML text is Unicode, and what the
// readers return goes into JSON (the pipeline's hashes and reports), which
// refuses anything else.
bool IsUtf8(const std::string& s) {
  size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    int extra = 0;
    uint32_t code = 0, min = 0;
    if (c < 0x80) {
      ++i;
      continue;
    }
    if ((c & 0xE0) == 0xC0) {
      extra = 1, code = c & 0x1F, min = 0x80;
    } else if ((c & 0xF0) == 0xE0) {
      extra = 2, code = c & 0x0F, min = 0x800;
    } else if ((c & 0xF8) == 0xF0) {
      extra = 3, code = c & 0x07, min = 0x10000;
    } else {
      return false;
    }
    for (int k = 1; k <= extra; ++k) {
      if (i + k >= s.size()) return false;
      const auto d = static_cast<unsigned char>(s[i + k]);
      if ((d & 0xC0) != 0x80) return false;
      code = (code << 6) | (d & 0x3F);
    }
    if (code < min || code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF)) return false;
    i += static_cast<size_t>(extra) + 1;
  }
  return true;
}

// What a value out of [lo, hi] should be, in the numbers' shortest form; an
// unbounded side (the type's limit) is left out.
std::string RangeRule(double lo, double hi) {
  const bool low = lo > -std::numeric_limits<double>::max() && lo != std::numeric_limits<int>::min();
  const bool high = hi < std::numeric_limits<double>::max() && hi != std::numeric_limits<int>::max();
  if (low && high) return "must be in [" + YamlNumber(lo) + ", " + YamlNumber(hi) + "]";
  if (low) return "must be at least " + YamlNumber(lo);
  return "must be at most " + YamlNumber(hi);
}

}  // namespace

YamlMap::YamlMap(YAML::Node node, std::shared_ptr<State> state, std::string path)
    : node_(std::move(node)), state_(std::move(state)), path_(std::move(path)) {}

YamlMap YamlMap::LoadString(const std::string& text, const std::string& name) {
  CheckFlowDepth(text, name);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw Error({.file = name, .line = e.mark.line + 1, .column = e.mark.column + 1, .rule = e.msg});
  }
  if (!root.IsMap()) throw Error({.file = name, .line = 1, .rule = "the top level must be a mapping"});
  auto state = std::make_shared<State>();
  state->file = name;
  return YamlMap(root, state, "");
}

YamlMap YamlMap::LoadFile(const std::filesystem::path& path) {
  return LoadString(ReadFile(path, kMaxYamlBytes), path.string());
}

std::string YamlMap::FieldPath(const std::string& key) const {
  return path_.empty() ? key : (key.empty() ? path_ : path_ + "." + key);
}

void YamlMap::FailAt(const YAML::Node& node, const std::string& key, const std::string& value,
                     const std::string& rule) const {
  const YAML::Mark mark = node.IsDefined() ? node.Mark() : node_.Mark();
  throw Error({.file = state_->file,
               .line = mark.line >= 0 ? mark.line + 1 : 0,
               .column = mark.column >= 0 ? mark.column + 1 : 0,
               .field = FieldPath(key),
               .value = value,
               .rule = rule});
}

void YamlMap::Fail(const std::string& key, const std::string& rule) const {
  const YAML::Node node = key.empty() ? node_ : node_[key];
  FailAt(node, key, "", rule);
}

bool YamlMap::Has(const std::string& key) const { return static_cast<bool>(node_[key]); }

bool YamlMap::IsMap(const std::string& key) const {
  const YAML::Node node = node_[key];
  return node && node.IsMap();
}

YAML::Node YamlMap::Get(const std::string& key) const {
  const YAML::Node node = node_[key];
  if (!node) FailAt(node_, key, "", "is required");
  state_->used.insert(FieldPath(key));
  return node;
}

double YamlMap::Number(const std::string& key, double lo, double hi) const {
  const YAML::Node node = Get(key);
  double x = 0;
  if (!node.IsScalar() || !YAML::convert<double>::decode(node, x)) {
    FailAt(node, key, node.IsScalar() ? node.Scalar() : "", "must be a number");
  }
  if (!std::isfinite(x)) FailAt(node, key, node.Scalar(), "must be finite");
  if (x < lo || x > hi) FailAt(node, key, node.Scalar(), RangeRule(lo, hi));
  return x;
}

int YamlMap::Integer(const std::string& key, int lo, int hi) const {
  const YAML::Node node = Get(key);
  long long x = 0;
  if (!node.IsScalar() || !YAML::convert<long long>::decode(node, x)) {
    FailAt(node, key, node.IsScalar() ? node.Scalar() : "", "must be a whole number");
  }
  if (x < lo || x > hi) FailAt(node, key, node.Scalar(), RangeRule(lo, hi));
  return static_cast<int>(x);
}

bool YamlMap::Bool(const std::string& key) const {
  const YAML::Node node = Get(key);
  bool x = false;
  if (!node.IsScalar() || !YAML::convert<bool>::decode(node, x)) {
    FailAt(node, key, node.IsScalar() ? node.Scalar() : "", "must be true or false");
  }
  return x;
}

std::string YamlMap::String(const std::string& key) const {
  const YAML::Node node = Get(key);
  if (!node.IsScalar()) FailAt(node, key, "", "must be a string");
  if (!IsUtf8(node.Scalar())) FailAt(node, key, "", "must be valid UTF-8 text");
  return node.Scalar();
}

std::string YamlMap::Choice(const std::string& key, const std::vector<std::string>& choices) const {
  const std::string s = String(key);
  for (const std::string& c : choices)
    if (s == c) return s;
  std::string list;
  for (const std::string& c : choices) list += (list.empty() ? "" : ", ") + c;
  FailAt(node_[key], key, s, "must be one of: " + list);
}

std::vector<double> YamlMap::Numbers(const std::string& key, int n) const {
  const YAML::Node node = Get(key);
  if (!node.IsSequence()) FailAt(node, key, "", "must be a list of numbers");
  if (n >= 0 && static_cast<int>(node.size()) != n) {
    FailAt(node, key, std::to_string(node.size()) + " values", "must have " + std::to_string(n) + " values");
  }
  std::vector<double> out;
  for (size_t i = 0; i < node.size(); ++i) {
    double x = 0;
    const YAML::Node item = node[i];
    if (!item.IsScalar() || !YAML::convert<double>::decode(item, x)) {
      FailAt(item, key + "[" + std::to_string(i) + "]", item.IsScalar() ? item.Scalar() : "", "must be a number");
    }
    if (!std::isfinite(x)) FailAt(item, key + "[" + std::to_string(i) + "]", item.Scalar(), "must be finite");
    out.push_back(x);
  }
  return out;
}

std::vector<std::string> YamlMap::Strings(const std::string& key) const {
  const YAML::Node node = Get(key);
  if (!node.IsSequence()) FailAt(node, key, "", "must be a list of strings");
  std::vector<std::string> out;
  for (size_t i = 0; i < node.size(); ++i) {
    const YAML::Node item = node[i];
    if (!item.IsScalar()) FailAt(item, key + "[" + std::to_string(i) + "]", "", "must be a string");
    if (!IsUtf8(item.Scalar())) FailAt(item, key + "[" + std::to_string(i) + "]", "", "must be valid UTF-8 text");
    out.push_back(item.Scalar());
  }
  return out;
}

Eigen::Vector3d YamlMap::Vector3(const std::string& key) const {
  const std::vector<double> v = Numbers(key, 3);
  return {v[0], v[1], v[2]};
}

double YamlMap::Number(const std::string& key, double fallback, double lo, double hi) const {
  return Has(key) ? Number(key, lo, hi) : fallback;
}

int YamlMap::Integer(const std::string& key, int fallback, int lo, int hi) const {
  return Has(key) ? Integer(key, lo, hi) : fallback;
}

bool YamlMap::Bool(const std::string& key, bool fallback) const { return Has(key) ? Bool(key) : fallback; }

std::string YamlMap::String(const std::string& key, const std::string& fallback) const {
  return Has(key) ? String(key) : fallback;
}

YamlMap YamlMap::Map(const std::string& key) const {
  const YAML::Node node = Get(key);
  if (!node.IsMap()) FailAt(node, key, "", "must be a mapping");
  return YamlMap(node, state_, FieldPath(key));
}

std::vector<YamlMap> YamlMap::MapList(const std::string& key) const {
  const YAML::Node node = Get(key);
  if (!node.IsSequence()) FailAt(node, key, "", "must be a list");
  std::vector<YamlMap> out;
  for (size_t i = 0; i < node.size(); ++i) {
    const std::string item_key = key + "[" + std::to_string(i) + "]";
    if (!node[i].IsMap()) FailAt(node[i], item_key, "", "must be a mapping");
    state_->used.insert(FieldPath(item_key));
    out.push_back(YamlMap(node[i], state_, FieldPath(item_key)));
  }
  return out;
}

void YamlMap::CheckAllKeysUsed() const { CheckKeysUsed(true); }
void YamlMap::CheckOwnKeysUsed() const { CheckKeysUsed(false); }

void YamlMap::CheckKeysUsed(bool recursive) const {
  std::set<std::string> seen;
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    // yaml-cpp takes any node as a key ("? [a, b]") and keeps duplicates, of
    // which lookups see only the first: both would be ignored silently.
    if (!it->first.IsScalar()) FailAt(it->first, "", "", "a key must be a plain name, not a list or mapping");
    const std::string key = it->first.Scalar();
    if (!seen.insert(key).second) FailAt(it->first, key, "", "duplicate key");
    const std::string full = FieldPath(key);
    if (!state_->used.count(full)) FailAt(it->first, key, "", "unknown key");
    if (!recursive) continue;
    if (it->second.IsMap()) {
      YamlMap(it->second, state_, full).CheckKeysUsed(true);
    } else if (it->second.IsSequence()) {
      for (size_t i = 0; i < it->second.size(); ++i) {
        if (it->second[i].IsMap()) YamlMap(it->second[i], state_, full + "[" + std::to_string(i) + "]").CheckKeysUsed(true);
      }
    }
  }
}

std::string YamlNumber(double x) {
  NFP_CHECK(std::isfinite(x));
  char buf[40];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, x);
  NFP_CHECK(ec == std::errc());
  std::string text(buf, end);
  const size_t e = text.find('e');
  if (e != std::string::npos && text.find('.') == std::string::npos) text.insert(e, ".0");
  return text;
}

YAML::Emitter& operator<<(YAML::Emitter& out, Shortest x) { return out << YamlNumber(x.value); }

std::string YamlMatrix(int rows, int cols, const double* data) {
  std::string out = "{rows: " + std::to_string(rows) + ", cols: " + std::to_string(cols) + ", dt: d, data: [";
  for (int i = 0; i < rows * cols; ++i) out += (i ? ", " : "") + YamlNumber(data[i]);
  return out + "]}";
}

std::vector<double> ReadYamlMatrix(const YamlMap& parent, const std::string& key, int rows, int cols) {
  const YamlMap m = parent.Map(key);
  m.Integer("rows", rows, rows);
  m.Integer("cols", cols, cols);
  m.Choice("dt", {"d"});
  std::vector<double> data = m.Numbers("data", rows * cols);
  m.CheckAllKeysUsed();
  return data;
}

}  // namespace nfp::io
