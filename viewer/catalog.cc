#include "nfp/viewer/catalog.h"

#include <algorithm>
#include <system_error>

#include "nfp/codec/wlf.h"
#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/viewer/levels.h"

namespace nfp::viewer {

namespace fs = std::filesystem;

const LightField* LoadedField::decoded_level(int level) const {
  const size_t n = static_cast<size_t>(level < 0 ? max_level() : std::min(level, max_level()));
  return n < decoded.size() && !decoded[n].data().empty() ? &decoded[n] : nullptr;
}

LoadedField LoadField(const fs::path& path, uint64_t max_file_bytes, uint64_t max_decode_bytes) {
  std::error_code ec;
  const uintmax_t size = fs::file_size(path, ec);
  if (ec) throw Error({.file = path.string(), .rule = "cannot be read: " + ec.message()});
  if (size > max_file_bytes) {
    throw Error({.file = path.string(), .value = std::to_string(size) + " bytes",
                 .rule = "is larger than the viewer's limit of " + std::to_string(max_file_bytes) +
                         " bytes (--max-file-mb)"});
  }
  LoadedField loaded = PrepareField(codec::ParseWlf(ReadFile(path, max_file_bytes), path.string()), max_decode_bytes);
  loaded.uncompressed_wlf = codec::SerializeWlf(loaded.field, 0);
  return loaded;
}

LoadedField PrepareField(codec::CompressedLightField field, uint64_t max_decode_bytes) {
  LoadedField loaded{.field = std::move(field), .levels = {}};
  const int levels = loaded.field.trees().front().levels().levels();
  for (int level = 0; level <= levels; ++level) loaded.levels.push_back(TruncateToLevel(loaded.field, level));
  loaded.decoded.resize(loaded.levels.size());
  const uint64_t decode_bytes =
      static_cast<uint64_t>(loaded.field.shape().samples()) * loaded.field.channels() * sizeof(float);
  uint64_t used = 0;
  for (int level = levels; level >= 0 && used + decode_bytes <= max_decode_bytes; --level, used += decode_bytes)
    loaded.decoded[level] = loaded.levels[level].Decode();
  return loaded;
}

FileCatalog::FileCatalog(std::vector<fs::path> paths, uint64_t max_file_bytes, uint64_t max_decode_bytes)
    : max_file_bytes_(max_file_bytes), max_decode_bytes_(max_decode_bytes) {
  NFP_CHECK(max_file_bytes > 0);
  for (fs::path& path : paths) entries_.push_back({.path = std::move(path)});
}

std::vector<std::string> FileCatalog::Refresh() {
  std::vector<std::string> lines;
  for (size_t i = 0; i < entries_.size(); ++i) {
    CatalogEntry current = entry(i);
    std::error_code size_ec, time_ec;
    const uintmax_t size = fs::file_size(current.path, size_ec);
    const fs::file_time_type mtime = fs::last_write_time(current.path, time_ec);
    const bool unchanged = current.seen && !size_ec && !time_ec && size == current.size_bytes && mtime == current.mtime;
    if (unchanged || (current.seen && (size_ec || time_ec) && !current.error.empty())) continue;
    CatalogEntry next{.path = current.path, .mtime = mtime, .size_bytes = size, .seen = true};
    try {
      next.loaded = std::make_shared<const LoadedField>(LoadField(current.path, max_file_bytes_, max_decode_bytes_));
      const codec::CompressedLightField& f = next.loaded->field;
      lines.push_back("read " + current.path.string() + ": " + f.shape().ToString() + ", " +
                      std::to_string(f.channels()) + " channel(s), patch " + f.patch().name + ", " +
                      std::to_string(next.loaded->max_level()) + " levels");
    } catch (const Error& e) {
      next.error = e.what();
      lines.push_back(std::string("error: ") + e.what());
    }
    std::lock_guard lock(mutex_);
    entries_[i] = std::move(next);
  }
  return lines;
}

CatalogEntry FileCatalog::entry(size_t index) const {
  std::lock_guard lock(mutex_);
  return entries_.at(index);
}

}  // namespace nfp::viewer
