// N independent items over `threads` std::threads, each with its own workspace.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <ctime>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace rik
{
  /// CPU time of the calling thread [s] (steady wall time where the platform has no
  /// per-thread CPU clock): what one item cost, whatever else the machine ran meanwhile.
  inline double thread_cpu_seconds()
  {
#if defined(CLOCK_THREAD_CPUTIME_ID)
    timespec now{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
    return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
#else
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
#endif
  }

  /// Wall time [s] of a steady clock.
  inline double wall_seconds()
  {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  }

  /// Number of threads to use for n items: `requested`, or every core if requested <= 0.
  inline int thread_count(int requested, std::size_t n)
  {
    int threads = requested > 0 ? requested : static_cast<int>(std::thread::hardware_concurrency());
    threads = std::max(threads, 1);
    return static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(threads), std::max<std::size_t>(n, 1)));
  }

  /// body(work, i) for i < n; make_work() builds one workspace (unique_ptr) per thread.
  /// Items are handed out one by one (their costs differ), so the results do not depend
  /// on the thread count. The first exception is rethrown after every thread has stopped.
  template<typename MakeWork, typename Body>
  void parallel_for(std::size_t n, int threads, const MakeWork & make_work, const Body & body)
  {
    std::atomic<std::size_t> next{0};
    std::exception_ptr error;
    std::mutex error_mutex;
    const auto run = [&]() {
      try
      {
        auto work = make_work();
        for (std::size_t i = next++; i < n; i = next++)
          body(*work, i);
      }
      catch (...)
      {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error)
          error = std::current_exception();
        next = n;
      }
    };
    const int count = thread_count(threads, n);
    std::vector<std::thread> pool;
    pool.reserve(static_cast<std::size_t>(count - 1));
    for (int t = 1; t < count; ++t)
      pool.emplace_back(run);
    run();
    for (auto & thread : pool)
      thread.join();
    if (error)
      std::rethrow_exception(error);
  }
} // namespace rik
