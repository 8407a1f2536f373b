// Content-hashed stages and an all-or-nothing output directory.
//
// A stage's key is the XXH3-64 hash of everything it depends on: the bytes
// of its input files, its configuration section (canonical JSON), the key of
// the stage before it, and the nfp version. After a stage runs, a record
// OUT_DIR/.stages/<stage>.json holds its key, its inputs' hashes and its
// outputs' hashes; a later run whose key matches and whose outputs are still
// there, byte for byte, reuses them instead of running the stage again.
//
// A run works in a staging directory beside OUT_DIR (".NAME.nfp-tmp-PID"),
// which starts as hard links to OUT_DIR's files; every writer replaces files
// by rename, so the links never modify OUT_DIR's own files. Commit() swaps
// the staging directory into place (renameat2 RENAME_EXCHANGE, atomic on
// Linux) and removes the old contents; a run that throws never commits, and
// the staging directory is removed, so OUT_DIR is left as it was.
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace nfp::pipeline {

// XXH3-64 of a file's bytes, read in chunks. Throws nfp::Error naming the
// file if it cannot be opened or read.
uint64_t HashFile(const std::filesystem::path& path);
std::string HexHash(uint64_t hash);  // 16 lower-case hex digits

// What a stage depends on, accumulated into one hash. Items are length
// prefixed, so ("ab", "c") and ("a", "bc") differ.
class StageKey {
 public:
  explicit StageKey(const std::string& stage);
  void Add(const std::string& label, const std::string& value);
  void AddJson(const std::string& label, const nlohmann::json& value) { Add(label, value.dump()); }
  // The file's content hash (HashFile), under `label` (the name as the
  // manifest gives it, so moving a capture does not change the key).
  void AddFile(const std::string& label, const std::filesystem::path& path);
  uint64_t value() const { return hash_; }
  std::string hex() const { return HexHash(hash_); }
  const nlohmann::json& inputs() const { return inputs_; }  // label -> hex of each item

 private:
  uint64_t hash_;
  nlohmann::json inputs_ = nlohmann::json::object();
};

// The output directory of one run (see the header comment).
class Workspace {
 public:
  // Prepares the staging directory for `out_dir`. Throws nfp::Error if
  // out_dir exists and is not a directory, or is a non-empty directory that
  // no earlier run wrote (no .stages/ in it): nfp does not take over folders.
  explicit Workspace(const std::filesystem::path& out_dir);
  ~Workspace();  // removes the staging directory unless committed
  Workspace(const Workspace&) = delete;
  Workspace& operator=(const Workspace&) = delete;

  const std::filesystem::path& dir() const { return staging_; }   // where stages write
  const std::filesystem::path& out_dir() const { return out_dir_; }

  // The stage's record if it has `key` and every recorded output is present
  // in dir() with its recorded hash; nullopt otherwise.
  std::optional<nlohmann::json> Reusable(const std::string& stage, const StageKey& key) const;
  // Deletes the outputs an earlier record of `stage` lists (before the stage
  // runs again, so outputs it no longer makes do not linger) and the record.
  void Forget(const std::string& stage);
  // Records `stage` as done with `key`: `outputs` (paths relative to dir())
  // are hashed; `summary` is kept in the record as it is. Atomic write.
  void Record(const std::string& stage, const StageKey& key, const std::vector<std::string>& outputs,
              double seconds, const nlohmann::json& summary);
  // Swaps dir() into out_dir (see the header comment). Throws nfp::Error
  // naming the path if a rename fails; out_dir is then as it was.
  void Commit();

 private:
  std::filesystem::path out_dir_;
  std::filesystem::path staging_;
  bool committed_ = false;
};

}  // namespace nfp::pipeline
