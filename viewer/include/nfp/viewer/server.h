// `nfp view`'s HTTP server: the viewer page, and frames rendered by the C++
// codec for it (frames.h), on the loopback interface only.
//
// Routes (GET): / and its two assets (viewer/web/, compiled in), /api/files
// (the files given, read again when changed, as JSON), /api/frame,
// /api/pick, /api/angular, /api/spatial, /api/illuminance (request.h),
// /api/farfield (the far-field C0, C90, C180, C270 planes, frames.h's
// FarField, as JSON), /api/colormap (the false-colour table). Nothing else: no file system path is ever served, and
// a request whose Host is not the loopback address it listens on is refused
// (a page elsewhere cannot reach it through a DNS name that resolves here).
// Bad requests get status 400 and {"error": message}; the server stays up.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace nfp::viewer {

struct ViewerOptions {
  int port = 8765;                            // 0: any free port
  uint64_t max_file_bytes = uint64_t{1} << 30;  // larger .wlf files are refused
  // Per file, the most bytes its levels' dense decodes may take (the full
  // level first; LoadField). 1 GiB: every level of a 32^4 RGB grid
  // (6 x 12 MiB), the full level of a 64^4 RGB one (192 MiB).
  uint64_t max_decode_bytes = uint64_t{1} << 30;
  int threads = 0;                            // rendering threads (0: all cores)
  bool log_requests = false;                  // one terminal line per request
  // Throws nfp::Error naming the field out of range.
  void Validate() const;
};

class ViewerServer {
 public:
  ViewerServer(std::vector<std::filesystem::path> files, const ViewerOptions& options);
  ~ViewerServer();
  ViewerServer(const ViewerServer&) = delete;
  ViewerServer& operator=(const ViewerServer&) = delete;

  // Reads the files (printing what it read, or why not, to stderr) and binds
  // 127.0.0.1:port. Returns the port. Throws nfp::Error naming the port if it
  // is in use or cannot be bound.
  int Bind();
  // Serves until Stop() (from another thread; it may come before Serve()
  // starts, or while it does). Call after Bind().
  void Serve();
  void Stop();
  std::string url() const;  // "http://127.0.0.1:PORT/"

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace nfp::viewer
