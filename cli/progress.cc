#include "cli/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace nfp::cli {

ProgressBar::ProgressBar(std::string label, int64_t total)
    : label_(std::move(label)), total_(std::max<int64_t>(1, total)), tty_(::isatty(STDERR_FILENO) == 1),
      start_(std::chrono::steady_clock::now()), last_draw_(start_) {}

ProgressBar::~ProgressBar() { Draw(done_, true); }

void ProgressBar::Update(int64_t done) {
  done_ = std::max(done_, std::min(done, total_));  // callers on several threads may report out of order
  const auto now = std::chrono::steady_clock::now();
  if (tty_) {
    if (now - last_draw_ < std::chrono::milliseconds(100)) return;
    last_draw_ = now;
    Draw(done_, false);
  } else {
    const int decile = static_cast<int>(10 * done_ / total_);
    if (decile == last_decile_) return;
    last_decile_ = decile;
    Draw(done_, false);
  }
}

void ProgressBar::Draw(int64_t done, bool final) {
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double fraction = double(done) / double(total_);
  const double eta = done > 0 ? seconds * (1.0 - fraction) / fraction : 0.0;
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(fraction * kWidth);
  std::string bar(static_cast<size_t>(filled), '#');
  bar.resize(kWidth, '.');
  std::fprintf(stderr, "%s%-12s [%s] %3.0f%% %lld/%lld  %.1f s%s", tty_ ? "\r" : "", label_.c_str(), bar.c_str(),
               100.0 * fraction, static_cast<long long>(done), static_cast<long long>(total_), final ? seconds : eta,
               final ? "      \n" : (tty_ ? " left" : " left\n"));
  std::fflush(stderr);
}

void StagedProgress::operator()(const std::string& stage, int64_t done, int64_t total) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!bar_ || stage != stage_) {
    bar_.reset();
    stage_ = stage;
    bar_ = std::make_unique<ProgressBar>(prefix_ + stage, total);
  }
  bar_->Update(done);
}

void StagedProgress::Finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  bar_.reset();
}

}  // namespace nfp::cli
