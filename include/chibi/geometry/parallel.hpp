#pragma once
/// @file geometry/parallel.hpp
/// @brief chibi's one parallel-for and its one thread policy.
///
/// Work is cut into fixed contiguous chunks that do not depend on the number of threads; threads
/// take chunks in turn and each chunk writes only its own outputs (or its own partial sums, added
/// in chunk order afterwards), so every result is the same on 1 or N threads. Small ranges run on
/// the calling thread. The thread count is, in order: the count a call is given, the count set
/// with chibi::set_thread_count, the hardware's (std::thread::hardware_concurrency).

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace chibi {

namespace geometry {
inline std::atomic<int>& thread_count_setting() {
  static std::atomic<int> setting{0};
  return setting;
}
}  // namespace geometry

/// @brief Sets the number of threads chibi's parallel loops use; 0 (the default) means the
/// hardware's. Results do not depend on it.
inline void set_thread_count(int threads) { geometry::thread_count_setting() = std::max(0, threads); }

/// @brief The number of threads a loop uses: `requested` when > 0, else the set_thread_count
/// value when > 0, else the hardware's (at least 1).
inline int thread_count(int requested = 0) {
  if (requested > 0) return requested;
  const int set = geometry::thread_count_setting();
  if (set > 0) return set;
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

}  // namespace chibi

namespace chibi::geometry {

/// @brief Splits [0, n) into `chunks` fixed contiguous chunks and calls f(chunk, begin, end) for
/// each, on up to thread_count(threads) threads when n >= min_parallel. The chunks do not depend
/// on the thread count, so a reduction over per-chunk partials in chunk order is deterministic.
/// The first exception thrown by f is rethrown here once every thread has stopped.
template <class F>
void parallel_chunks(std::ptrdiff_t n, std::ptrdiff_t chunks, F&& f, std::ptrdiff_t min_parallel = 20000,
                     int threads = 0) {
  chunks = std::max<std::ptrdiff_t>(1, chunks);
  const std::ptrdiff_t size = (n + chunks - 1) / chunks;
  auto run_chunk = [&](std::ptrdiff_t c) {
    const std::ptrdiff_t b = std::min(n, c * size), e = std::min(n, b + size);
    f(static_cast<int>(c), b, e);
  };
  const int t = static_cast<int>(std::min<std::ptrdiff_t>(thread_count(threads), chunks));
  if (t <= 1 || n < min_parallel) {
    for (std::ptrdiff_t c = 0; c < chunks; ++c) run_chunk(c);
    return;
  }
  std::atomic<std::ptrdiff_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&]() {
    try {
      for (std::ptrdiff_t c = next++; c < chunks; c = next++) run_chunk(c);
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      next = chunks;
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(t - 1));
  for (int k = 1; k < t; ++k) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

/// @brief Calls f(begin, end) on blocks that cover [0, n), one block per thread, in parallel when
/// n >= min_parallel. For loops whose work per index is independent.
template <class F>
void parallel_blocks(std::ptrdiff_t n, F&& f, std::ptrdiff_t min_parallel = 20000, int threads = 0) {
  const int t = thread_count(threads);
  if (t <= 1 || n < min_parallel) {
    f(std::ptrdiff_t(0), n);
    return;
  }
  parallel_chunks(
      n, t, [&f](int, std::ptrdiff_t b, std::ptrdiff_t e) { f(b, e); }, min_parallel, t);
}

}  // namespace chibi::geometry
