#pragma once
/// \file
/// Running independent experiment jobs on a few threads. std::execution::par would need
/// TBB at run time for GCC's implementation; a small pool of std::jthread over an atomic
/// job counter is all the experiments need (jobs are whole simulated drives, milliseconds
/// to seconds each, so scheduling overhead does not matter).

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace tagnav::repro {

/// Calls job(i) for every i in [0, count) on up to `threads` threads (>= 1; 1 runs inline,
/// in order). Each job must touch only its own outputs. The first exception thrown by a job
/// stops handing out further jobs and is rethrown here after all threads joined.
inline void parallel_for(std::size_t count, unsigned threads,
                         const std::function<void(std::size_t)>& job) {
  if (threads <= 1 || count <= 1) {
    for (std::size_t i = 0; i < count; ++i) job(i);
    return;
  }
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  {
    std::vector<std::jthread> pool;
    const std::size_t n_threads = std::min<std::size_t>(threads, count);
    pool.reserve(n_threads);
    for (std::size_t t = 0; t < n_threads; ++t) {
      pool.emplace_back([&] {
        for (std::size_t i = next++; i < count && !failed; i = next++) {
          try {
            job(i);
          } catch (...) {
            const std::lock_guard lock(error_mutex);
            if (!error) error = std::current_exception();
            failed = true;
          }
        }
      });
    }
  }  // jthreads join here
  if (error) std::rethrow_exception(error);
}

}  // namespace tagnav::repro
