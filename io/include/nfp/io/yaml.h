// Strict reading of YAML configuration files (scenes, rigs, pipeline configs).
//
// Every value read is checked: type, finiteness (yaml-cpp returns NaN and Inf
// for .nan and .inf without complaint), range. Keys a reader did not ask for
// are errors (a misspelt key must not be silently ignored). Every error is an
// nfp::Error naming the file, line, column and dotted field path.
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <filesystem>
#include <limits>
#include <memory>
#include <set>
#include <string>
#include <vector>

namespace nfp::io {

inline constexpr uint64_t kMaxYamlBytes = 4 << 20;  // configuration files are small
inline constexpr int kMaxYamlFlowDepth = 64;        // yaml-cpp recurses per nesting level

// A YAML mapping being read. Copies share the record of keys read.
class YamlMap {
 public:
  // Parses `path`. Throws nfp::Error on I/O or syntax errors (with line and
  // column), on files over kMaxYamlBytes, or if the top level is not a mapping.
  static YamlMap LoadFile(const std::filesystem::path& path);
  // Parses `text` as if it came from file `name` (for tests and embedded defaults).
  static YamlMap LoadString(const std::string& text, const std::string& name);

  bool Has(const std::string& key) const;
  bool IsMap(const std::string& key) const;  // present and a mapping (does not mark it read)
  // Required values; throw if missing, of the wrong type, non-finite or out of [lo, hi].
  double Number(const std::string& key, double lo = -std::numeric_limits<double>::max(),
                double hi = std::numeric_limits<double>::max()) const;
  int Integer(const std::string& key, int lo = std::numeric_limits<int>::min(),
              int hi = std::numeric_limits<int>::max()) const;
  bool Bool(const std::string& key) const;
  std::string String(const std::string& key) const;
  // One of `choices`.
  std::string Choice(const std::string& key, const std::vector<std::string>& choices) const;
  // A list of exactly `n` numbers (any n when n < 0).
  std::vector<double> Numbers(const std::string& key, int n = -1) const;
  Eigen::Vector3d Vector3(const std::string& key) const;
  std::vector<std::string> Strings(const std::string& key) const;  // a list of scalars
  // Optional values: `fallback` when the key is absent, checked like the above when present.
  double Number(const std::string& key, double fallback, double lo, double hi) const;
  int Integer(const std::string& key, int fallback, int lo, int hi) const;
  bool Bool(const std::string& key, bool fallback) const;
  std::string String(const std::string& key, const std::string& fallback) const;

  YamlMap Map(const std::string& key) const;               // a nested mapping
  std::vector<YamlMap> MapList(const std::string& key) const;  // a list of mappings

  // Throws nfp::Error naming the first key that was never read.
  void CheckAllKeysUsed() const;
  // The same for this mapping's own keys only, not those of the mappings in
  // it (a reader that checks each nested section itself).
  void CheckOwnKeysUsed() const;
  // Throws nfp::Error about `key` (or this map, when empty) with `rule`.
  [[noreturn]] void Fail(const std::string& key, const std::string& rule) const;

  const std::string& file() const { return state_->file; }
  const std::string& path() const { return path_; }  // dotted, "" at the top

 private:
  struct State {
    std::string file;
    std::set<std::string> used;  // full dotted paths read
  };
  YamlMap(YAML::Node node, std::shared_ptr<State> state, std::string path);
  YAML::Node Get(const std::string& key) const;  // required, marks it used
  std::string FieldPath(const std::string& key) const;
  void CheckKeysUsed(bool recursive) const;
  [[noreturn]] void FailAt(const YAML::Node& node, const std::string& key, const std::string& value,
                           const std::string& rule) const;

  YAML::Node node_;
  std::shared_ptr<State> state_;
  std::string path_;
};

// Shortest text that reads back as the same double; an exponent form gets a
// ".0" so YAML 1.1 readers (PyYAML) read a number, not a string. x must be finite.
std::string YamlNumber(double x);
// A double that a YAML::Emitter writes as YamlNumber does (`out << Shortest{x}`),
// a plain scalar: 0.05, not the 0.050000000000000003 that 17 digits give.
struct Shortest {
  double value;
};
YAML::Emitter& operator<<(YAML::Emitter& out, Shortest x);
// A row-major matrix as cv::FileStorage reads it without a tag (plain YAML
// readers read it too): "{rows: R, cols: C, dt: d, data: [...]}".
std::string YamlMatrix(int rows, int cols, const double* data);
// Reads such a matrix from `parent`[key]; throws nfp::Error unless it has
// exactly `rows` x `cols` finite values.
std::vector<double> ReadYamlMatrix(const YamlMap& parent, const std::string& key, int rows, int cols);

}  // namespace nfp::io
