#include "nfp/pipeline/stage_cache.h"

#include <fcntl.h>
#include <stdio.h>
#include <unistd.h>
#include <xxhash.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <memory>

#include "nfp/core/error.h"
#include "nfp/core/file_io.h"

namespace nfp::pipeline {
namespace {

namespace fs = std::filesystem;

constexpr uint64_t kMaxRecordBytes = 16 << 20;  // a stage record is a few kilobytes
constexpr size_t kHashChunkBytes = 1 << 20;

struct StateDeleter {
  void operator()(XXH3_state_t* s) const { XXH3_freeState(s); }
};

// Hard links of every file under `from` into `to` (directories created),
// so that the staging directory starts as the old output without copying.
void LinkTree(const fs::path& from, const fs::path& to) {
  fs::create_directories(to);
  for (const fs::directory_entry& e : fs::directory_iterator(from)) {
    const fs::path target = to / e.path().filename();
    if (e.is_directory() && !e.is_symlink()) {
      LinkTree(e.path(), target);
    } else if (e.is_regular_file()) {
      std::error_code ec;
      fs::create_hard_link(e.path(), target, ec);
      if (ec) fs::copy_file(e.path(), target);
    } else {
      fs::copy(e.path(), target, fs::copy_options::copy_symlinks);
    }
  }
}

fs::path RecordPath(const fs::path& dir, const std::string& stage) { return dir / ".stages" / (stage + ".json"); }

std::optional<nlohmann::json> ReadRecord(const fs::path& dir, const std::string& stage) {
  const fs::path path = RecordPath(dir, stage);
  if (!fs::exists(path)) return std::nullopt;
  // A damaged record is only a cache miss: the stage runs again.
  nlohmann::json j = nlohmann::json::parse(ReadFile(path, kMaxRecordBytes), nullptr, false);
  if (j.is_discarded() || !j.is_object()) return std::nullopt;
  return j;
}

}  // namespace

uint64_t HashFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error({.file = path.string(), .rule = std::string("cannot open: ") + std::strerror(errno)});
  std::unique_ptr<XXH3_state_t, StateDeleter> state(XXH3_createState());
  NFP_CHECK(state != nullptr);
  XXH3_64bits_reset(state.get());
  std::vector<char> buffer(kHashChunkBytes);
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    XXH3_64bits_update(state.get(), buffer.data(), static_cast<size_t>(in.gcount()));
  }
  if (in.bad()) throw Error({.file = path.string(), .rule = "read failed"});
  return XXH3_64bits_digest(state.get());
}

std::string HexHash(uint64_t hash) {
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(hash));
  return text;
}

StageKey::StageKey(const std::string& stage) : hash_(XXH3_64bits(stage.data(), stage.size())) {}

void StageKey::Add(const std::string& label, const std::string& value) {
  const uint64_t item = XXH3_64bits(value.data(), value.size());
  std::string bytes;
  const uint64_t sizes[2] = {label.size(), value.size()};
  bytes.append(reinterpret_cast<const char*>(&hash_), sizeof hash_);
  bytes.append(reinterpret_cast<const char*>(sizes), sizeof sizes);
  bytes += label;
  bytes.append(reinterpret_cast<const char*>(&item), sizeof item);
  hash_ = XXH3_64bits(bytes.data(), bytes.size());
  inputs_[label] = HexHash(item);
}

void StageKey::AddFile(const std::string& label, const fs::path& path) { Add(label, HexHash(HashFile(path))); }

Workspace::Workspace(const fs::path& out_dir) {
  fs::path out = fs::absolute(out_dir).lexically_normal();
  if (!out.has_filename()) out = out.parent_path();  // "out/" -> "out"
  out_dir_ = out;
  if (fs::exists(out_dir_)) {
    if (!fs::is_directory(out_dir_)) {
      throw Error({.file = out_dir_.string(), .field = "-o", .rule = "exists and is not a directory"});
    }
    if (!fs::is_empty(out_dir_) && !fs::is_directory(out_dir_ / ".stages")) {
      throw Error({.file = out_dir_.string(), .field = "-o",
                   .rule = "is a non-empty directory that nfp process did not write (no .stages/); "
                           "give a new or empty directory"});
    }
  }
  fs::create_directories(out_dir_.parent_path());
  staging_ = out_dir_.parent_path() / ("." + out_dir_.filename().string() + ".nfp-tmp-" + std::to_string(::getpid()));
  fs::remove_all(staging_);  // a leftover of a killed run with the same pid
  if (fs::exists(out_dir_)) {
    LinkTree(out_dir_, staging_);
  } else {
    fs::create_directories(staging_);
  }
  fs::create_directories(staging_ / ".stages");
}

Workspace::~Workspace() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

std::optional<nlohmann::json> Workspace::Reusable(const std::string& stage, const StageKey& key) const {
  std::optional<nlohmann::json> record = ReadRecord(staging_, stage);
  if (!record || record->value("key", "") != key.hex()) return std::nullopt;
  const nlohmann::json outputs = record->value("outputs", nlohmann::json::object());
  if (!outputs.is_object()) return std::nullopt;
  for (const auto& [file, hash] : outputs.items()) {
    const fs::path path = staging_ / file;
    if (!fs::is_regular_file(path) || !hash.is_string() || HexHash(HashFile(path)) != hash.get<std::string>()) {
      return std::nullopt;
    }
  }
  return record;
}

void Workspace::Forget(const std::string& stage) {
  if (std::optional<nlohmann::json> record = ReadRecord(staging_, stage)) {
    const nlohmann::json outputs = record->value("outputs", nlohmann::json::object());
    if (outputs.is_object()) {
      for (const auto& [file, hash] : outputs.items()) {
        const fs::path path = (staging_ / file).lexically_normal();
        // Only files inside the staging directory: a record is data, not trusted.
        const auto rel = path.lexically_relative(staging_);
        if (!rel.empty() && *rel.begin() != "..") fs::remove(path);
      }
    }
  }
  fs::remove(RecordPath(staging_, stage));
}

void Workspace::Record(const std::string& stage, const StageKey& key, const std::vector<std::string>& outputs,
                       double seconds, const nlohmann::json& summary) {
  nlohmann::json record = {{"stage", stage}, {"key", key.hex()}, {"inputs", key.inputs()},
                           {"seconds", seconds}, {"summary", summary}};
  nlohmann::json out = nlohmann::json::object();
  for (const std::string& file : outputs) out[file] = HexHash(HashFile(staging_ / file));
  record["outputs"] = out;
  WriteFileAtomic(RecordPath(staging_, stage), record.dump(2) + "\n");
}

void Workspace::Commit() {
  NFP_CHECK(!committed_);
  if (!fs::exists(out_dir_)) {
    if (::rename(staging_.c_str(), out_dir_.c_str()) != 0) {
      throw Error({.file = out_dir_.string(), .rule = std::string("rename failed: ") + std::strerror(errno)});
    }
  } else if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, out_dir_.c_str(), RENAME_EXCHANGE) == 0) {
    // staging_ now holds the old contents.
    std::error_code ec;
    fs::remove_all(staging_, ec);
  } else {
    // A file system without RENAME_EXCHANGE: two renames, with a short window
    // in which OUT_DIR is absent (never half-written).
    const fs::path old = staging_.string() + "-old";
    if (::rename(out_dir_.c_str(), old.c_str()) != 0 || ::rename(staging_.c_str(), out_dir_.c_str()) != 0) {
      const int err = errno;
      if (!fs::exists(out_dir_) && fs::exists(old)) ::rename(old.c_str(), out_dir_.c_str());
      throw Error({.file = out_dir_.string(), .rule = std::string("rename failed: ") + std::strerror(err)});
    }
    std::error_code ec;
    fs::remove_all(old, ec);
  }
  committed_ = true;
}

}  // namespace nfp::pipeline
