// A minimal parallel loop for the photometry queries (receivers, directions).
#pragma once

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

namespace nfp::photometry::internal {

// Runs body(i) for i in [0, n) on `threads` threads (0: all cores). Each
// i is one independent query, so results never depend on the thread count.
template <class Body>
void ParallelFor(size_t n, int threads, Body&& body) {
  int t = threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  t = static_cast<int>(std::min<size_t>(static_cast<size_t>(t), std::max<size_t>(n, 1)));
  std::atomic<size_t> next{0};
  auto work = [&] {
    for (size_t i = next++; i < n; i = next++) body(i);
  };
  std::vector<std::thread> pool;
  for (int k = 1; k < t; ++k) pool.emplace_back(work);
  work();
  for (std::thread& th : pool) th.join();
}

}  // namespace nfp::photometry::internal
