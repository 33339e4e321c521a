#include <atomic>
#include <catch2/catch.hpp>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "core/error.h"
#include "core/parallel.h"
#include "support/error_of.h"

using fsd::test::errorOf;

TEST_CASE("WorkerPool: worker w is one thread in every run, and worker_done runs there",
          "[core][parallel]") {
  std::mutex mutex;
  std::map<int, std::thread::id> threadOf;
  std::map<int, std::thread::id> doneOn;
  bool sameThread = true;
  std::vector<std::atomic<int>> hits(300);
  {
    fsd::WorkerPool pool(3, [&](int w) {
      std::lock_guard<std::mutex> lock(mutex);
      doneOn[w] = std::this_thread::get_id();
    });
    REQUIRE(pool.threads() == 3);
    for (int run = 0; run < 3; ++run) {
      pool.run(100, {}, [&](int w, long long i) {
        std::lock_guard<std::mutex> lock(mutex);
        const auto id = std::this_thread::get_id();
        if (threadOf.count(w) && threadOf[w] != id) sameThread = false;
        threadOf[w] = id;
        ++hits[static_cast<std::size_t>(run * 100 + i)];
      });
    }
    pool.run(0, {}, [&](int, long long) { FAIL("no index in an empty run"); });
    pool.finish();
    REQUIRE_THROWS_AS(pool.run(1, {}, [](int, long long) {}), std::logic_error);
  }
  REQUIRE(sameThread);
  for (const auto& h : hits) REQUIRE(h == 1);
  for (const auto& [w, id] : threadOf) REQUIRE(doneOn.at(w) == id);
}

TEST_CASE("WorkerPool: a failed run reports its lowest failing index, and the pool goes on",
          "[core][parallel]") {
  fsd::WorkerPool pool(2);
  const std::string msg = errorOf([&] {
    pool.run(50, {}, [](int, long long i) {
      if (i == 7 || i == 9) throw fsd::Error("bad " + std::to_string(i));
    });
  });
  REQUIRE(msg == "bad 7");
  std::atomic<int> n{0};
  pool.run(20, {}, [&](int, long long) { ++n; });
  REQUIRE(n == 20);
}

TEST_CASE("parallelEpisodes: a worker_done error is reported when no job failed",
          "[core][parallel]") {
  fsd::ParallelOptions o;
  o.threads = 2;
  o.worker_done = [](int) { throw fsd::Error("clean-up failed"); };
  REQUIRE(errorOf([&] { fsd::parallelEpisodes(10, o, [](int, long long) {}); }) ==
          "clean-up failed");
  // A job's failure wins over the clean-up's.
  REQUIRE(errorOf([&] {
            fsd::parallelEpisodes(10, o, [](int, long long i) {
              if (i == 3) throw fsd::Error("job 3");
            });
          }) == "job 3");
}
