#include "core/parallel.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace fsd {

void parallelEpisodes(long long count, const ParallelOptions& options,
                      const std::function<void(int worker, long long index)>& run) {
  if (count <= 0) return;
  const int threads = static_cast<int>(std::min<long long>(std::max(1, options.threads), count));
  std::atomic<long long> next{0}, done{0};
  std::atomic<bool> failed{false};
  std::mutex mutex;
  long long first_failure = -1;
  std::exception_ptr failure;

  auto worker = [&](int t) {
    while (!failed) {
      const long long i = next++;
      if (i >= count) break;
      try {
        run(t, i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (first_failure < 0 || i < first_failure) {
          first_failure = i;
          failure = std::current_exception();
        }
        failed = true;
      }
      ++done;
    }
    if (options.worker_done) {
      try {
        options.worker_done(t);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        // A job's failure is the one to report; a clean-up failure only when there is none.
        if (!failure) failure = std::current_exception();
        failed = true;
      }
    }
  };

  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(threads));
  for (int t = 0; t < threads; ++t) pool.emplace_back(worker, t);
  if (options.progress) {
    // Short sleeps, so that a pool that finishes early does not wait out the interval.
    const int slice_ms = 50;
    const int slices = std::max(1, options.progress_interval_ms / slice_ms);
    for (int tick = 0; done < count && !failed; ++tick) {
      if (tick % slices == 0) options.progress(done, count);
      std::this_thread::sleep_for(std::chrono::milliseconds(slice_ms));
    }
  }
  for (auto& th : pool) th.join();
  if (failure) std::rethrow_exception(failure);
}

}  // namespace fsd
