// The episode pool: independent jobs by index on a few threads, with results stored by index by
// the caller, so that output never depends on the thread count or on timing.
#pragma once

#include <functional>
#include <memory>

namespace fsd {

using ProgressFn = std::function<void(long long done, long long total)>;

struct ParallelOptions {
  int threads = 1;      // at least one is used
  ProgressFn progress;  // called from the calling thread, about 4 times a second
  int progress_interval_ms = 250;
  // Called on each worker thread after its last job, failed or not: per-thread state that
  // belongs to its thread (a GL context is current only where it was made) is released there.
  std::function<void(int worker)> worker_done;
};

// Calls run(worker, index) for every index in [0, count), worker in [0, threads) naming the thread
// so that the caller can keep per-thread state (a simulator per world, counters). Indices are
// handed out in increasing order. When jobs throw, no new index is handed out, the running ones
// finish, and the exception of the LOWEST failing index is rethrown: every index below it was
// handed out, so the error reported is the same whatever the thread count or timing.
void parallelEpisodes(long long count, const ParallelOptions& options,
                      const std::function<void(int worker, long long index)>& run);

// The same pool kept for several runs (the rounds of a distributed evaluation): its threads
// live from construction to finish(), so per-thread state (a GL context) stays on the thread
// that made it across runs. Worker w is the same thread in every run. Not copyable.
class WorkerPool {
 public:
  // `threads` (at least one) workers; worker_done(w) runs on each of them at finish().
  explicit WorkerPool(int threads, std::function<void(int worker)> worker_done = {});
  ~WorkerPool();  // finish(), its error dropped
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;
  int threads() const;
  // One run, as parallelEpisodes (options.threads and options.worker_done are the pool's, not
  // read here): blocks until every index ran, or rethrows the lowest failing index's error.
  void run(long long count, const ParallelOptions& options,
           const std::function<void(int worker, long long index)>& fn);
  // Ends the workers (worker_done on each) and joins them; rethrows a worker_done error. Only
  // the first call does anything.
  void finish();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace fsd
