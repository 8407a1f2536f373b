// A terminal progress bar for long stages. Debian 12 packages no C++
// progress-bar library (p-ranav/indicators is not in bookworm), so this is
// the small one the CLI needs: a bar with a count, rate and ETA, redrawn at
// most 10 times a second on a terminal, or a line every 10 % when stderr is
// not a terminal (CI logs stay readable).
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

namespace nfp::cli {

class ProgressBar {
 public:
  ProgressBar(std::string label, int64_t total);
  ~ProgressBar();  // finishes the line
  // Sets the number of units done (monotone; thread-safe callers serialise).
  void Update(int64_t done);

 private:
  void Draw(int64_t done, bool final);

  std::string label_;
  int64_t total_;
  bool tty_;
  int last_decile_ = -1;
  std::chrono::steady_clock::time_point start_, last_draw_;
  int64_t done_ = 0;
};

// One bar per stage for a progress callback that reports (stage, done,
// total), as SimulateCapture, Resample and CalibrateCapture do: a new stage
// finishes the previous bar. Thread-safe. Pass it as std::ref(progress).
class StagedProgress {
 public:
  explicit StagedProgress(std::string label_prefix = "") : prefix_(std::move(label_prefix)) {}
  void operator()(const std::string& stage, int64_t done, int64_t total);
  void Finish();  // ends the current bar's line

 private:
  std::mutex mutex_;
  std::string prefix_;
  std::string stage_;
  std::unique_ptr<ProgressBar> bar_;
};

}  // namespace nfp::cli
