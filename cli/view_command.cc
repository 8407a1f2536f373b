// nfp view: the interactive viewer. Serves a page on the loopback interface
// that orbits a camera around the luminaire, with frames rendered by the
// codec level by level (viewer/, docs/viewer.md). Ctrl-C ends it.
#include <pthread.h>
#include <signal.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "cli/commands.h"
#include "nfp/core/file_io.h"
#include "nfp/viewer/server.h"
#include "nfp/viewer/standalone.h"

namespace nfp::cli {
namespace {

struct ViewArgs {
  std::vector<std::string> inputs;
  int port = viewer::ViewerOptions{}.port;
  double max_file_mb = 1024.0;
  double max_decode_mb = 1024.0;
  int threads = 0;
  bool log_requests = false;
  std::string html;  // write the standalone page here instead of serving
};

int RunView(const ViewArgs& a) {
  viewer::ViewerOptions options;
  options.port = a.port;
  options.max_file_bytes = static_cast<uint64_t>(a.max_file_mb * 1024.0 * 1024.0);
  options.max_decode_bytes = static_cast<uint64_t>(a.max_decode_mb * 1024.0 * 1024.0);
  options.threads = a.threads;
  options.log_requests = a.log_requests;
  std::vector<std::filesystem::path> files(a.inputs.begin(), a.inputs.end());
  if (!a.html.empty()) {
    const std::string page = viewer::StandalonePage(files, options.max_file_bytes);
    WriteFileAtomic(a.html, page);
    std::printf("nfp view: wrote %s (%zu bytes): open it in a browser, no server needed\n", a.html.c_str(), page.size());
    return 0;
  }
  viewer::ViewerServer server(std::move(files), options);

  // SIGINT and SIGTERM are taken by this thread alone (sigwait), so the
  // server's threads never see them and Ctrl-C stops it cleanly.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  server.Bind();
  std::printf("nfp view: serving %zu file(s) at %s (loopback only; Ctrl-C ends it)\n", a.inputs.size(),
              server.url().c_str());
  std::fflush(stdout);
  std::thread serving([&server] { server.Serve(); });
  int signal_number = 0;
  sigwait(&stop_signals, &signal_number);
  server.Stop();
  serving.join();
  std::printf("nfp view: stopped (%s)\n", signal_number == SIGINT ? "interrupt" : "terminate");
  return 0;
}

}  // namespace

void SetupView(CLI::App& app, Run& run) {
  auto a = std::make_shared<ViewArgs>();
  app.add_option("inputs", a->inputs, "compressed light field(s) (.wlf), one per patch of the luminaire")->required();
  app.add_option("--port", a->port, "TCP port on 127.0.0.1 (0: any free port)")->capture_default_str()->check(CLI::Range(0, 65535));
  app.add_option("--max-file-mb", a->max_file_mb, "refuse .wlf files larger than this (MiB)")
      ->capture_default_str()->check(CLI::Range(0.001, 4096.0));
  app.add_option("--max-decode-mb", a->max_decode_mb,
                 "per file, memory for dense decodes of its levels (MiB; frames of levels that do not fit walk the "
                 "tree, slower; 0: none)")
      ->capture_default_str()->check(CLI::Range(0.0, 65536.0));
  app.add_option("--threads", a->threads, "rendering threads (0: all cores)")->check(CLI::NonNegativeNumber);
  app.add_flag("--log-requests", a->log_requests, "print one line per HTTP request");
  app.add_option("--html", a->html,
                 "write the viewer as one self-contained page here (the files, the page and its WebAssembly "
                 "renderer inlined; frames in the browser from file://, no server) and exit");
  app.callback([&run, a] { run = [a] { return RunView(*a); }; });
}

}  // namespace nfp::cli
