#pragma once
/// @file detail/parallel.hpp
/// @brief A minimal deterministic parallel-for over index ranges (std::thread; no pool). Each
/// thread gets one contiguous block and writes only its own outputs, so results do not depend on
/// the number of threads. Small ranges run on the calling thread.

#include <algorithm>
#include <cstddef>
#include <thread>
#include <vector>

namespace chibi::detail {

/// Threads used for large loops: 2 by default (the machines chibi is tuned for have 2 cores),
/// at most std::thread::hardware_concurrency().
inline unsigned loop_threads() {
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  return std::min(2u, hw);
}

/// Calls f(begin, end) on blocks that cover [0, n); in parallel when n >= min_parallel.
template <class F>
void parallel_blocks(std::ptrdiff_t n, F&& f, std::ptrdiff_t min_parallel = 20000) {
  const unsigned t = loop_threads();
  if (t <= 1 || n < min_parallel) {
    f(std::ptrdiff_t(0), n);
    return;
  }
  std::vector<std::thread> pool;
  const std::ptrdiff_t chunk = (n + std::ptrdiff_t(t) - 1) / std::ptrdiff_t(t);
  for (unsigned k = 1; k < t; ++k) {
    const std::ptrdiff_t b = std::ptrdiff_t(k) * chunk, e = std::min(n, b + chunk);
    if (b < e) pool.emplace_back([&f, b, e] { f(b, e); });
  }
  f(std::ptrdiff_t(0), std::min(n, chunk));
  for (auto& th : pool) th.join();
}

}  // namespace chibi::detail

namespace chibi::detail {

/// Splits [0, n) into `chunks` fixed contiguous chunks (independent of the thread count, so a
/// reduction over chunk partials in chunk order is deterministic) and calls f(chunk, begin, end)
/// for each, on up to loop_threads() threads when n >= min_parallel.
template <class F>
void parallel_chunks(std::ptrdiff_t n, int chunks, F&& f, std::ptrdiff_t min_parallel = 20000) {
  const std::ptrdiff_t size = (n + chunks - 1) / std::max(1, chunks);
  auto run = [&](int c0, int c1) {
    for (int c = c0; c < c1; ++c) {
      const std::ptrdiff_t b = std::min(n, std::ptrdiff_t(c) * size), e = std::min(n, b + size);
      f(c, b, e);
    }
  };
  const unsigned t = loop_threads();
  if (t <= 1 || n < min_parallel || chunks < 2) {
    run(0, chunks);
    return;
  }
  const int half = chunks / 2;
  std::thread th([&] { run(half, chunks); });
  run(0, half);
  th.join();
}

}  // namespace chibi::detail
