#include "nfp/viewer/server.h"

#include <netinet/in.h>
#include <netinet/tcp.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <thread>
#include <nlohmann/json.hpp>

#include "nfp/core/error.h"
#include "nfp/viewer/assets.h"
#include "nfp/viewer/catalog.h"
#include "nfp/viewer/frames.h"
#include "viewer/page_json.h"

// Last: <resolv.h>, which it includes, defines a macro `_res` that breaks
// Eigen's headers when they come after it.
#include <httplib.h>

namespace nfp::viewer {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kLoopback = "127.0.0.1";

double MillisecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

void SendError(httplib::Response& res, int status, const std::string& message) {
  res.status = status;
  res.set_content(json{{"error", message}}.dump(), "application/json");
}

// Whether the build embedded the page's WebAssembly renderer (viewer/wasm/).
bool HasWasmRenderer() {
  for (const WebAsset& asset : WebAssets())
    if (asset.path == "/nfp_wasm.wasm") return true;
  return false;
}

json ColourMapJson() {
  json table = json::array();
  for (const auto& c : InfernoTable()) table.push_back(json::array({c[0], c[1], c[2]}));
  return table;
}

}  // namespace

void ViewerOptions::Validate() const {
  if (port < 0 || port > 65535) throw Error({.field = "--port", .value = std::to_string(port), .rule = "must be in [0, 65535]"});
  if (max_file_bytes == 0) throw Error({.field = "--max-file-mb", .rule = "must be positive"});
  if (threads < 0) throw Error({.field = "--threads", .value = std::to_string(threads), .rule = "must be >= 0"});
}

struct ViewerServer::State {
  ViewerOptions options;
  FileCatalog catalog;
  httplib::Server http;
  int port = 0;
  std::mutex render_mutex;  // one render at a time: each already uses every core
  // The illuminance of the files last asked for (under render_mutex).
  std::vector<std::shared_ptr<const LoadedField>> near_field_fields;
  std::shared_ptr<const photometry::NearFieldIlluminance> near_field;
  std::atomic<bool> serving{false};
  std::atomic<bool> stop_requested{false};

  State(std::vector<fs::path> files, const ViewerOptions& o) : options(o), catalog(std::move(files), o.max_file_bytes, o.max_decode_bytes) {}

  void Log(const std::string& line) const {
    std::fprintf(stderr, "nfp view: %s\n", line.c_str());
    std::fflush(stderr);
  }
  void Refresh() {
    for (const std::string& line : catalog.Refresh()) Log(line);
  }
  // The fields that read, with their catalog indices.
  std::vector<std::shared_ptr<const LoadedField>> Loaded(std::vector<size_t>* indices = nullptr) const {
    std::vector<std::shared_ptr<const LoadedField>> out;
    for (size_t i = 0; i < catalog.size(); ++i) {
      CatalogEntry e = catalog.entry(i);
      if (!e.loaded) continue;
      out.push_back(e.loaded);
      if (indices) indices->push_back(i);
    }
    return out;
  }

  json FilesJson() {
    Refresh();
    return internal::FilesJson(catalog, HasWasmRenderer());
  }

  void Frame(const httplib::Request& req, httplib::Response& res) {
    const FrameRequest request = ParseFrameRequest(req.params);
    const auto fields = Loaded();
    int max_level = 0;
    for (const auto& f : fields) max_level = std::max(max_level, f->max_level());
    if (request.level > max_level) {
      throw Error({.field = "level", .value = std::to_string(request.level),
                   .rule = "must be at most " + std::to_string(max_level) + " (the deepest tree)"});
    }
    std::lock_guard lock(render_mutex);
    const auto start = std::chrono::steady_clock::now();
    const render::View view = RenderFrame(fields, request, options.threads);
    const double render_ms = MillisecondsSince(start);
    res.set_header("X-Nfp-Width", std::to_string(view.width()));
    res.set_header("X-Nfp-Height", std::to_string(view.height()));
    res.set_header("X-Nfp-Channels", std::to_string(view.channels()));
    res.set_header("X-Nfp-Level", std::to_string(request.level < 0 ? max_level : request.level));
    res.set_header("X-Nfp-Max-Level", std::to_string(max_level));
    res.set_header("X-Nfp-Render-Ms", std::to_string(render_ms));
    double exposure = request.exposure;
    if (request.auto_exposure) {
      exposure = render::AutoExposure(view);
      // Every digit, so that the page's `nfp render --exposure` is this one.
      char text[40];
      std::snprintf(text, sizeof text, "%.17g", exposure);
      res.set_header("X-Nfp-Auto-Exposure", text);
    }
    res.set_header("X-Nfp-Render-Args", CameraArgs(request.camera));
    if (request.codes == FrameRequest::Codes::kFloat) {
      res.set_content(ViewBytes(view), "application/octet-stream");
      return;
    }
    res.set_header("X-Nfp-Bytes-Per-Pixel", std::to_string(CodeBytesPerPixel(view, request.codes)));
    res.set_content(CodeBytes(view, request.codes, exposure), "application/octet-stream");
  }

  // The file as the page's WebAssembly renderer reads it: every section
  // uncompressed (LoadedField::uncompressed_wlf), the same field.
  void Wlf(const httplib::Request& req, httplib::Response& res) {
    const int file = ParseFileRequest(req.params);
    if (static_cast<size_t>(file) >= catalog.size()) {
      throw Error({.field = "file", .value = std::to_string(file),
                   .rule = "no such file: this server has " + std::to_string(catalog.size())});
    }
    const CatalogEntry entry = catalog.entry(static_cast<size_t>(file));
    if (!entry.loaded) throw Error({.field = "file", .value = std::to_string(file), .rule = entry.error});
    res.set_header("X-Nfp-Path", entry.path.string());
    const std::string& bytes = entry.loaded->uncompressed_wlf;
    res.set_content(bytes.data(), bytes.size(), "application/octet-stream");
  }

  void Pick(const httplib::Request& req, httplib::Response& res) {
    const PickRequest request = ParsePickRequest(req.params);
    std::vector<size_t> indices;
    const auto fields = Loaded(&indices);
    const std::optional<viewer::Pick> pick = PickPatch(fields, request);
    json out = {{"hit", pick.has_value()}};
    if (pick) {
      out["file"] = indices[pick->field];
      out["u"] = pick->q[0];
      out["v"] = pick->q[1];
      out["kappa"] = pick->q[2];
      out["lambda"] = pick->q[3];
    }
    res.set_content(out.dump(), "application/json");
  }

  void Slice(const httplib::Request& req, httplib::Response& res, bool angular) {
    const SliceRequest request =
        angular ? ParseSliceRequest(req.params, "u", "v") : ParseSliceRequest(req.params, "kappa", "lambda");
    if (static_cast<size_t>(request.file) >= catalog.size()) {
      throw Error({.field = "file", .value = std::to_string(request.file),
                   .rule = "no such file: this server has " + std::to_string(catalog.size())});
    }
    const CatalogEntry entry = catalog.entry(static_cast<size_t>(request.file));
    if (!entry.loaded) throw Error({.field = "file", .value = std::to_string(request.file), .rule = entry.error});
    const auto start = std::chrono::steady_clock::now();
    const codec::Image image = angular ? AngularSlice(*entry.loaded, request) : SpatialSlice(*entry.loaded, request);
    res.set_header("X-Nfp-Width", std::to_string(image.width));
    res.set_header("X-Nfp-Height", std::to_string(image.height));
    res.set_header("X-Nfp-Channels", std::to_string(image.channels));
    res.set_header("X-Nfp-Render-Ms", std::to_string(MillisecondsSince(start)));
    res.set_content(ImageBytes(image), "application/octet-stream");
  }

  // The loaded fields and their paths (the names photometry's errors give).
  std::vector<std::shared_ptr<const LoadedField>> LoadedWithNames(std::vector<std::string>& names) const {
    std::vector<size_t> indices;
    auto fields = Loaded(&indices);
    for (size_t i : indices) names.push_back(catalog.entry(i).path.string());
    return fields;
  }

  void FarFieldCurves(const httplib::Request& req, httplib::Response& res) {
    CheckNoParams(req);
    std::vector<std::string> names;
    const auto fields = LoadedWithNames(names);
    const auto start = std::chrono::steady_clock::now();
    json out = internal::FarFieldJson(fields, names);
    if (out["available"]) out["ms"] = MillisecondsSince(start);
    res.set_content(out.dump(), "application/json");
  }

  void IlluminanceMap(const httplib::Request& req, httplib::Response& res) {
    const IlluminanceRequest request = ParseIlluminanceRequest(req.params);
    std::vector<std::string> names;
    const auto fields = LoadedWithNames(names);
    std::lock_guard lock(render_mutex);  // it uses every core too
    const auto start = std::chrono::steady_clock::now();
    // The angular images once per set of files read (a file read again is a new set).
    if (near_field_fields != fields) {
      near_field = NearField(fields, names, options.threads);
      near_field_fields = fields;
    }
    const std::vector<double> lux = Illuminance(*near_field, request.plane);
    double peak = 0.0, mean = 0.0;
    for (double e : lux) {
      peak = std::max(peak, e);
      mean += e / static_cast<double>(lux.size());
    }
    codec::Image image;
    image.width = request.plane.nx;
    image.height = request.plane.ny;
    image.channels = 1;
    image.data.assign(lux.begin(), lux.end());
    res.set_header("X-Nfp-Width", std::to_string(image.width));
    res.set_header("X-Nfp-Height", std::to_string(image.height));
    res.set_header("X-Nfp-Channels", "1");
    res.set_header("X-Nfp-Max-Lx", std::to_string(peak));
    res.set_header("X-Nfp-Mean-Lx", std::to_string(mean));
    res.set_header("X-Nfp-Render-Ms", std::to_string(MillisecondsSince(start)));
    res.set_header("X-Nfp-Illuminance-Args", IlluminanceArgs(request.plane));
    res.set_content(ImageBytes(image), "application/octet-stream");
  }

  static void CheckNoParams(const httplib::Request& req) {
    if (!req.params.empty()) {
      throw Error({.field = req.params.begin()->first, .value = req.params.begin()->second,
                   .rule = "unknown parameter (" + req.path + " takes none)"});
    }
  }

  // Wraps a handler: input errors become 400 with the message, in the page
  // and in the terminal; the server goes on.
  template <typename Fn>
  httplib::Server::Handler Guard(Fn fn) {
    return [this, fn](const httplib::Request& req, httplib::Response& res) {
      try {
        fn(req, res);
      } catch (const Error& e) {
        Log("request " + req.path + ": " + e.what());
        SendError(res, 400, e.what());
      }
    };
  }

  void Routes() {
    const std::string allowed_host = std::string(kLoopback) + ":" + std::to_string(port);
    const std::string allowed_localhost = "localhost:" + std::to_string(port);
    http.set_pre_routing_handler([this, allowed_host, allowed_localhost](const httplib::Request& req,
                                                                         httplib::Response& res) {
      if (options.log_requests) Log(req.method + " " + req.target);
      const std::string host = req.get_header_value("Host");
      if (host != allowed_host && host != allowed_localhost) {
        SendError(res, 403, "host '" + host + "' refused: this server answers only http://" + allowed_host + "/");
        return httplib::Server::HandlerResponse::Handled;
      }
      return httplib::Server::HandlerResponse::Unhandled;
    });
    for (const WebAsset& asset : WebAssets()) {
      http.Get(std::string(asset.path), [asset](const httplib::Request&, httplib::Response& res) {
        res.set_content(asset.body.data(), asset.body.size(), std::string(asset.content_type).c_str());
        res.set_header("Cache-Control", "no-store");
      });
    }
    http.Get("/api/files", Guard([this](const httplib::Request&, httplib::Response& res) {
               res.set_content(FilesJson().dump(), "application/json");
             }));
    http.Get("/api/frame", Guard([this](const httplib::Request& q, httplib::Response& r) { Frame(q, r); }));
    http.Get("/api/wlf", Guard([this](const httplib::Request& q, httplib::Response& r) { Wlf(q, r); }));
    http.Get("/api/pick", Guard([this](const httplib::Request& q, httplib::Response& r) { Pick(q, r); }));
    http.Get("/api/angular", Guard([this](const httplib::Request& q, httplib::Response& r) { Slice(q, r, true); }));
    http.Get("/api/spatial", Guard([this](const httplib::Request& q, httplib::Response& r) { Slice(q, r, false); }));
    http.Get("/api/farfield", Guard([this](const httplib::Request& q, httplib::Response& r) { FarFieldCurves(q, r); }));
    http.Get("/api/illuminance", Guard([this](const httplib::Request& q, httplib::Response& r) { IlluminanceMap(q, r); }));
    http.Get("/api/colormap", [](const httplib::Request&, httplib::Response& res) {
      res.set_content(ColourMapJson().dump(), "application/json");
    });
    http.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
      if (res.status == 404) {
        SendError(res, 404, "not found: " + req.path + " (this server serves only its page and the files it was given)");
      }
    });
    http.set_exception_handler([this](const httplib::Request& req, httplib::Response& res, std::exception_ptr ep) {
      std::string what = "unknown exception";
      try {
        std::rethrow_exception(ep);
      } catch (const std::exception& e) {
        what = e.what();
      } catch (...) {
      }
      Log("internal error in " + req.path + ": " + what);
      SendError(res, 500, "internal error: " + what);
    });
  }
};

ViewerServer::ViewerServer(std::vector<fs::path> files, const ViewerOptions& options) {
  options.Validate();
  if (files.empty()) throw Error({.field = "files", .rule = "give at least one .wlf file"});
  state_ = std::make_unique<State>(std::move(files), options);
}

ViewerServer::~ViewerServer() = default;

int ViewerServer::Bind() {
  state_->Refresh();
  // httplib's default also sets SO_REUSEPORT, with which a second server
  // binds the same port and shares its connections: keep SO_REUSEADDR alone
  // (a restart may reuse a port in TIME_WAIT), so a port in use is an error.
  // TCP_NODELAY (inherited by accepted sockets): a frame's headers and body
  // go out as two writes, and Nagle's algorithm with delayed ACKs holds the
  // second for up to 40 ms on loopback.
  state_->http.set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    setsockopt(sock, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof yes);
  });
  const int requested = state_->options.port;
  const int port = requested == 0 ? state_->http.bind_to_any_port(kLoopback)
                                  : (state_->http.bind_to_port(kLoopback, requested) ? requested : -1);
  if (port <= 0) {
    throw Error({.field = "--port", .value = std::to_string(requested),
                 .rule = std::string("cannot listen on ") + kLoopback + ":" + std::to_string(requested) +
                         ": the port is in use (or not allowed); choose another with --port, or 0 for any free port"});
  }
  state_->port = port;
  state_->Routes();
  return port;
}

void ViewerServer::Serve() {
  NFP_CHECK(state_->port > 0);
  state_->serving = true;
  if (state_->stop_requested) return;
  state_->http.listen_after_bind();
}

void ViewerServer::Stop() {
  // httplib's stop() does nothing before its loop runs: a Stop() that comes
  // while Serve() is starting waits for the loop, and one that comes before
  // Serve() makes it return at once.
  state_->stop_requested = true;
  if (!state_->serving) return;
  while (!state_->http.is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  state_->http.stop();
}

std::string ViewerServer::url() const { return "http://" + std::string(kLoopback) + ":" + std::to_string(state_->port) + "/"; }

}  // namespace nfp::viewer
