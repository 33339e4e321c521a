// The VLSF buffer: latest wins, versions count up, and readers on other threads never see a
// torn snapshot or a version older than one they saw.
#include <atomic>
#include <catch2/catch.hpp>
#include <thread>
#include <vector>

#include "agent/slow/vlsf_buffer.h"

using fsd::agent::slow::VlsfBuffer;
using fsd::agent::slow::VlsfSnapshot;
using fsd::nn::Mat;

namespace {

// Every entry of version v's tokens is determined by v, so a mix of two versions shows.
Mat<float> tokensOf(std::uint64_t v, int dim, int n) {
  Mat<float> m(dim, n);
  for (int c = 0; c < n; ++c)
    for (int r = 0; r < dim; ++r) m(r, c) = float(v) + float(r + dim * c) * 1e-3f;
  return m;
}

}  // namespace

TEST_CASE("VLSF buffer: empty, then latest wins with versions 1, 2, ...", "[slow][vlsf]") {
  VlsfBuffer buffer(4, 3);
  VlsfSnapshot s;
  REQUIRE(buffer.version() == 0);
  REQUIRE_FALSE(buffer.read(s));
  REQUIRE_FALSE(buffer.hasNewerThan(0));
  REQUIRE(buffer.publish(tokensOf(7, 4, 3), 0, 0.0) == 1);
  REQUIRE(buffer.publish(tokensOf(8, 4, 3), 1, 2.5) == 2);
  REQUIRE(buffer.hasNewerThan(1));
  REQUIRE_FALSE(buffer.hasNewerThan(2));
  REQUIRE(buffer.read(s));
  REQUIRE(s.version == 2);
  REQUIRE(s.step == 1);
  REQUIRE(s.frame_time_s == 2.5);
  REQUIRE(s.tokens == tokensOf(8, 4, 3));
  VlsfSnapshot t;
  REQUIRE_FALSE(buffer.readIfNewer(2, t));
  REQUIRE(t.version == 0);
  REQUIRE(buffer.readIfNewer(1, t));
  REQUIRE(t.version == 2);
  REQUIRE_THROWS_AS(buffer.publish(Mat<float>::Zero(4, 2), 2, 3.0), std::invalid_argument);
  REQUIRE_THROWS_AS(VlsfBuffer(4, 3, 1), std::invalid_argument);
}

TEST_CASE("VLSF buffer under a writer and three reader threads", "[slow][vlsf]") {
  const int dim = 128, n = 8;
  const std::uint64_t versions = 20000;
  VlsfBuffer buffer(dim, n, 2);  // two slots: readers meet the writer as often as can be
  std::vector<Mat<float>> payloads;
  for (std::uint64_t v = 1; v <= 64; ++v) payloads.push_back(tokensOf(v, dim, n));
  std::atomic<bool> done{false};
  std::atomic<long> reads{0}, failures{0};
  auto reader = [&] {
    VlsfSnapshot s;
    std::uint64_t last = 0;
    while (!done.load(std::memory_order_acquire) || last < versions) {
      if (!buffer.readIfNewer(last, s)) continue;
      ++reads;
      // The payload cycles through 64 patterns; the step and time are the version's.
      const std::uint64_t pattern = (s.version - 1) % 64 + 1;
      const bool consistent = s.tokens == tokensOf(pattern, dim, n) &&
                              s.step == std::int64_t(s.version) * 3 &&
                              s.frame_time_s == double(s.version) * 0.5;
      if (!consistent || s.version <= last) ++failures;
      last = s.version;
    }
  };
  std::vector<std::thread> readers;
  for (int i = 0; i < 3; ++i) readers.emplace_back(reader);
  std::thread writer([&] {
    for (std::uint64_t v = 1; v <= versions; ++v) {
      const std::uint64_t got =
          buffer.publish(payloads[(v - 1) % 64], std::int64_t(v) * 3, double(v) * 0.5);
      if (got != v) ++failures;
    }
    done.store(true, std::memory_order_release);
  });
  writer.join();
  for (auto& r : readers) r.join();
  INFO("reads " << reads.load());
  REQUIRE(failures.load() == 0);
  REQUIRE(reads.load() >= 3);  // every reader at least saw the last version
  REQUIRE(buffer.version() == versions);
}
