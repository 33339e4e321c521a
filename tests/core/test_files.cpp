#include <atomic>
#include <catch2/catch.hpp>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "core/error.h"
#include "core/files.h"
#include "core/parallel.h"
#include "support/error_of.h"
#include "support/support.h"

namespace fs = std::filesystem;

using fsd::test::errorOf;

TEST_CASE("the atomic writer leaves only the target, and refuses a missing folder",
          "[core][files]") {
  fsd::test::TempDir dir("core-files");
  const std::string file = dir / "a.txt";
  fsd::writeFileAtomic(file, "one");
  fsd::writeFileAtomic(file, "two");
  CHECK(fsd::readTextFile(file) == "two");
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) entries += e.exists();
  CHECK(entries == 1);
  CHECK(errorOf([&] { fsd::writeFileAtomic(dir / "no/such/b.txt", "x"); }) ==
        dir / "no/such/b.txt" + ": cannot write: folder " + dir / "no/such" + " does not exist");
  CHECK(errorOf([&] { fsd::readTextFile(dir.str()); }) ==
        dir.str() + ": expected a file, got a directory");
}

TEST_CASE("resolveRelativeTo resolves against the naming file", "[core][files]") {
  CHECK(fsd::resolveRelativeTo("data/set/train.jsonl", "worlds/a.json") ==
        "data/set/worlds/a.json");
  CHECK(fsd::resolveRelativeTo("data/x.json", "../w.json") == "w.json");
  CHECK(fsd::resolveRelativeTo("data/x.json", "/abs/w.json") == "/abs/w.json");
}

TEST_CASE("parallelEpisodes runs every index once, on every thread count", "[core][parallel]") {
  for (int threads : {1, 2, 5}) {
    std::vector<std::atomic<int>> hits(257);
    fsd::ParallelOptions o;
    o.threads = threads;
    fsd::parallelEpisodes(257, o, [&](int worker, long long i) {
      CHECK(worker >= 0);
      CHECK(worker < threads);
      ++hits[static_cast<std::size_t>(i)];
    });
    for (auto& h : hits) CHECK(h == 1);
  }
}

TEST_CASE("parallelEpisodes reports the lowest failing index", "[core][parallel]") {
  for (int threads : {1, 2, 4}) {
    for (int round = 0; round < 20; ++round) {
      fsd::ParallelOptions o;
      o.threads = threads;
      const std::string msg = errorOf([&] {
        fsd::parallelEpisodes(100, o, [&](int, long long i) {
          // Later failures are quicker, so that on several threads they are often seen first.
          if (i == 40) std::this_thread::sleep_for(std::chrono::milliseconds(2));
          if (i == 40 || i == 41 || i == 90) throw fsd::Error("episode " + std::to_string(i));
        });
      });
      CHECK(msg == "episode 40");
    }
  }
}

TEST_CASE("parallelEpisodes keeps a non-Error exception as it is", "[core][parallel]") {
  fsd::ParallelOptions o;
  o.threads = 2;
  CHECK_THROWS_AS(fsd::parallelEpisodes(4, o,
                                        [](int, long long i) {
                                          if (i == 1) throw std::logic_error("bug");
                                        }),
                  std::logic_error);
  long long last = -1;
  o.progress = [&](long long done, long long total) {
    CHECK(total == 3);
    CHECK(done >= last);
    last = done;
  };
  fsd::parallelEpisodes(3, o, [](int, long long) {});
}

TEST_CASE("parallelEpisodes calls worker_done once on each worker's own thread",
          "[core][parallel]") {
  for (bool fail : {false, true}) {
    std::mutex mutex;
    std::vector<std::thread::id> jobThread(2), doneThread(2);
    std::vector<int> doneCalls(2, 0);
    fsd::ParallelOptions o;
    o.threads = 2;
    o.worker_done = [&](int worker) {
      std::lock_guard<std::mutex> lock(mutex);
      ++doneCalls[std::size_t(worker)];
      doneThread[std::size_t(worker)] = std::this_thread::get_id();
    };
    const std::string msg = errorOf([&] {
      fsd::parallelEpisodes(20, o, [&](int worker, long long i) {
        {
          std::lock_guard<std::mutex> lock(mutex);
          jobThread[std::size_t(worker)] = std::this_thread::get_id();
        }
        // Both workers take a job before either can finish.
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
        if (fail && i == 3) throw fsd::Error("episode 3");
      });
    });
    CHECK(msg == (fail ? "episode 3" : ""));
    for (int w = 0; w < 2; ++w) {
      CHECK(doneCalls[std::size_t(w)] == 1);
      CHECK(doneThread[std::size_t(w)] == jobThread[std::size_t(w)]);
    }
  }
}
