// The files a viewer was given, and nothing else: each .wlf is read (under a
// size limit), cut into its levels of detail (levels.h), and read again when
// it changes on disk, so a bad file can be fixed while the server runs.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "nfp/codec/codec.h"

namespace nfp::viewer {

// One file read successfully.
struct LoadedField {
  codec::CompressedLightField field;
  // levels[n]: the tree cut to level n (TruncateToLevel), n in [0, levels()];
  // the last one is the full tree.
  std::vector<codec::CompressedLightField> levels;
  // decoded[n]: levels[n].Decode(), where it fits the decode limit (the full
  // level first, then the finer levels): frames of that level read the array
  // (16 loads a quadrilinear ray) instead of walking the tree (16 walks).
  // Empty (no data) where not decoded.
  std::vector<LightField> decoded;
  // The file as SerializeWlf(field, 0) writes it, every section uncompressed:
  // what the page's WebAssembly renderer reads (it has no zstd). Empty from PrepareField.
  std::string uncompressed_wlf;
  int max_level() const { return static_cast<int>(levels.size()) - 1; }
  // The decode of level n (clamped as frames are), or null.
  const LightField* decoded_level(int level) const;
};

struct CatalogEntry {
  std::filesystem::path path;
  std::shared_ptr<const LoadedField> loaded;  // null when the file could not be read
  std::string error;                          // why not (nfp::Error's message, naming the file)
  // What the file was when last read, to notice a change.
  std::filesystem::file_time_type mtime{};
  uintmax_t size_bytes = 0;
  bool seen = false;
};

class FileCatalog {
 public:
  // Reads nothing yet: Refresh does. max_file_bytes > 0; max_decode_bytes
  // as LoadField.
  FileCatalog(std::vector<std::filesystem::path> paths, uint64_t max_file_bytes, uint64_t max_decode_bytes);

  // Reads each file that is new, or whose size or modification time changed.
  // Returns one line per file read, for the terminal ("read PATH: ..." or
  // the error). Never throws for a bad file: its entry carries the error.
  std::vector<std::string> Refresh();

  size_t size() const { return entries_.size(); }
  // A copy, safe to use while another thread refreshes.
  CatalogEntry entry(size_t index) const;

 private:
  uint64_t max_file_bytes_;
  uint64_t max_decode_bytes_;
  mutable std::mutex mutex_;
  std::vector<CatalogEntry> entries_;
};

// Reads and parses one .wlf: nfp::Error (naming the file) if it is larger
// than max_file_bytes, unreadable or invalid. Decodes its levels, the full
// one first, then from the finest down, while their decodes take at most
// max_decode_bytes together (0: none).
LoadedField LoadField(const std::filesystem::path& path, uint64_t max_file_bytes, uint64_t max_decode_bytes);
// LoadField's levels and decodes of a field already parsed (the page's
// WebAssembly renderer parses the bytes the server sends).
LoadedField PrepareField(codec::CompressedLightField field, uint64_t max_decode_bytes);

}  // namespace nfp::viewer
