// The viewer as one self-contained HTML page: viewer/web/'s page, its render
// worker and WebAssembly module, and the files' bytes inlined, so that the
// page orbits the luminaire from file:// with no server (report.html embeds
// it). Frames are the worker's, the same as `nfp view`'s; what the server
// computes on demand (slices, picks, the receiver map) says it needs
// `nfp view`; the far-field curves are computed here and inlined.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace nfp::viewer {

// Whether this build has the WebAssembly renderer the page needs (viewer/wasm/).
bool HasStandalonePage();

// The page for `files`, each named in it by names[i] (the path as given
// where `names` is empty): relative to where the page will be, for the
// `nfp render` command it prints. Throws
// nfp::Error naming the file if one cannot be read (larger than
// max_file_bytes, damaged), or if the build has no WebAssembly renderer.
std::string StandalonePage(const std::vector<std::filesystem::path>& files, uint64_t max_file_bytes,
                           const std::vector<std::string>& names = {});

}  // namespace nfp::viewer
