#include "core/parallel.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <utility>
#include <vector>

namespace fsd {

struct WorkerPool::State {
  std::function<void(int)> worker_done;
  std::vector<std::thread> threads;
  std::mutex mutex;
  std::condition_variable wake, idle;
  // The current run: written under `mutex` by run(), read by the workers of its generation.
  long long generation = 0, count = 0;
  const std::function<void(int, long long)>* fn = nullptr;
  std::atomic<long long> next{0}, done{0};
  std::atomic<bool> failed{false};
  long long first_failure = -1;
  std::exception_ptr failure, cleanup_failure;
  int busy = 0;  // workers still in the current run
  bool stopping = false, finished = false;

  void work(int t) {
    long long seen = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mutex);
        wake.wait(lock, [&] { return stopping || generation != seen; });
        if (generation == seen) break;  // stopping, no run pending
        seen = generation;
      }
      while (!failed) {
        const long long i = next++;
        if (i >= count) break;
        try {
          (*fn)(t, i);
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
      std::lock_guard<std::mutex> lock(mutex);
      if (--busy == 0) idle.notify_all();
    }
    if (worker_done) {
      try {
        worker_done(t);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!cleanup_failure) cleanup_failure = std::current_exception();
      }
    }
  }
};

WorkerPool::WorkerPool(int threads, std::function<void(int)> worker_done)
    : state_(std::make_unique<State>()) {
  state_->worker_done = std::move(worker_done);
  const int n = std::max(1, threads);
  state_->threads.reserve(static_cast<std::size_t>(n));
  for (int t = 0; t < n; ++t) state_->threads.emplace_back([this, t] { state_->work(t); });
}

WorkerPool::~WorkerPool() {
  try {
    finish();
  } catch (...) {
    // A destructor must not throw; finish() reports it to a caller that asks.
  }
}

int WorkerPool::threads() const {
  return static_cast<int>(state_->threads.size());
}

void WorkerPool::run(long long count, const ParallelOptions& options,
                     const std::function<void(int, long long)>& fn) {
  State& s = *state_;
  if (s.finished) throw std::logic_error("WorkerPool::run after finish");
  if (count <= 0) return;
  {
    std::lock_guard<std::mutex> lock(s.mutex);
    s.count = count;
    s.fn = &fn;
    s.next = 0;
    s.done = 0;
    s.failed = false;
    s.first_failure = -1;
    s.failure = nullptr;
    s.busy = threads();
    ++s.generation;
  }
  s.wake.notify_all();
  if (options.progress) {
    // Short sleeps, so that a run that finishes early does not wait out the interval.
    const int slice_ms = 50;
    const int slices = std::max(1, options.progress_interval_ms / slice_ms);
    for (int tick = 0; s.done < count && !s.failed; ++tick) {
      if (tick % slices == 0) options.progress(s.done, count);
      std::this_thread::sleep_for(std::chrono::milliseconds(slice_ms));
    }
  }
  std::unique_lock<std::mutex> lock(s.mutex);
  s.idle.wait(lock, [&] { return s.busy == 0; });
  s.fn = nullptr;
  if (s.failure) std::rethrow_exception(std::exchange(s.failure, nullptr));
}

void WorkerPool::finish() {
  State& s = *state_;
  if (s.finished) return;
  s.finished = true;
  {
    std::lock_guard<std::mutex> lock(s.mutex);
    s.stopping = true;
  }
  s.wake.notify_all();
  for (auto& th : s.threads) th.join();
  if (s.cleanup_failure) std::rethrow_exception(std::exchange(s.cleanup_failure, nullptr));
}

void parallelEpisodes(long long count, const ParallelOptions& options,
                      const std::function<void(int worker, long long index)>& run) {
  if (count <= 0) return;
  const int threads = static_cast<int>(std::min<long long>(std::max(1, options.threads), count));
  WorkerPool pool(threads, options.worker_done);
  try {
    pool.run(count, options, run);
  } catch (...) {
    // A job's failure is the one to report; the clean-up's is dropped with it.
    try {
      pool.finish();
    } catch (...) {
    }
    throw;
  }
  pool.finish();
}

}  // namespace fsd
