// What the TM-25 and Zemax binary ray readers share (internal): opening a
// file and reading its header's bytes, reading a chunk of float records, and
// the checks every ray passes whatever the format (finite values, a unit
// direction in columns 3 to 5).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "fail.h"

namespace nfp::photometry::internal {

// A direction's length may be off 1 by this much: float writers normalise
// to about 1e-7, and a reader that renormalises (as LightTools' does) would
// hide anything larger.
constexpr double kUnitTolerance = 1e-3;

// Opens `path` into `in` and returns its first min(size, max_header_bytes)
// bytes; *file_bytes gets its size. Throws nfp::Error naming `name`.
inline std::string OpenRayFile(const std::filesystem::path& path, const std::string& name, uint64_t max_header_bytes,
                               std::ifstream* in, uint64_t* file_bytes) {
  in->open(path, std::ios::binary);
  if (!*in) Fail(name, "", "", "cannot open for reading");
  in->seekg(0, std::ios::end);
  const std::streamoff size = in->tellg();
  if (size < 0) Fail(name, "", "", "cannot determine the file size");
  in->seekg(0);
  std::string prefix(static_cast<size_t>(std::min<uint64_t>(static_cast<uint64_t>(size), max_header_bytes)), '\0');
  if (!in->read(prefix.data(), static_cast<std::streamsize>(prefix.size()))) Fail(name, "", "", "read failed");
  *file_bytes = static_cast<uint64_t>(size);
  return prefix;
}

// Replaces *rays with up to `max_rays` of the `total` records (`columns`
// floats each) left after `*done`, read from `in`, checked by `check(rays,
// count, first)`; advances *done and returns how many; 0 at the end.
inline size_t ReadRayRecords(std::ifstream& in, const std::string& name, uint64_t total, int columns,
                             size_t max_rays, uint64_t* done, std::vector<float>* rays,
                             const std::function<void(const float*, size_t, uint64_t)>& check) {
  const size_t n = static_cast<size_t>(std::min<uint64_t>(max_rays, total - *done));
  rays->resize(n * static_cast<size_t>(columns));
  if (n == 0) return 0;
  if (!in.read(reinterpret_cast<char*>(rays->data()), static_cast<std::streamsize>(n * 4 * columns)))
    Fail(name, "rays", "", "read failed (the file shrank while being read?)");
  check(rays->data(), n, *done);
  *done += n;
  return n;
}

// Checks `count` records of `columns` floats, the first being ray number
// `first` at byte `first_offset`: every value finite, columns 3 to 5 a unit
// direction (else `unit_rule`), then the format's own rules,
// `rules(ray, fail)`, where fail(column, rule) throws nfp::Error naming the
// ray, its offset and the column. A template, not std::function: it runs
// once per ray of files of millions.
template <typename Rules>
void CheckRayRecords(const float* rays, size_t count, int columns, uint64_t first, uint64_t first_offset,
                     const std::string& name, const char* unit_rule, const Rules& rules) {
  const uint64_t record_bytes = 4 * static_cast<uint64_t>(columns);
  for (size_t r = 0; r < count; ++r) {
    const float* ray = rays + r * static_cast<size_t>(columns);
    const auto fail = [&](int column, const std::string& rule) {
      FailAt(name, "rays (offset " + std::to_string(first_offset + r * record_bytes) + ")",
             "ray " + std::to_string(first + r) + " column " + std::to_string(column), std::to_string(ray[column]),
             rule);
    };
    for (int i = 0; i < columns; ++i)
      if (!std::isfinite(ray[i])) fail(i, "must be finite");
    const double norm = std::sqrt(double(ray[3]) * ray[3] + double(ray[4]) * ray[4] + double(ray[5]) * ray[5]);
    if (std::abs(norm - 1.0) > kUnitTolerance) fail(3, unit_rule);
    rules(ray, fail);
  }
}

}  // namespace nfp::photometry::internal
