#include <catch2/catch.hpp>
#include <stdexcept>

#include "core/cluster.h"
#include "support/error_of.h"

using namespace fsd;
using fsd::test::errorOf;

TEST_CASE("cluster: one process is rank 0 of 1, and the collectives are identities") {
  REQUIRE(cluster::rank() == 0);
  REQUIRE(cluster::size() == 1);
  REQUIRE_FALSE(cluster::distributed());
  REQUIRE(cluster::gather("abc") == std::vector<std::string>{"abc"});
  REQUIRE(cluster::broadcast("xyz") == "xyz");
  std::vector<float> v{1.5f, -2};
  cluster::allReduceSum(v.data(), v.size());
  REQUIRE(v == std::vector<float>{1.5f, -2});
  cluster::PendingSum pending = cluster::startSum(v.data(), v.size());
  pending.wait();
  REQUIRE(v == std::vector<float>{1.5f, -2});
  REQUIRE(cluster::rankName(0) == "rank 0 of 1");
}

TEST_CASE(
    "cluster: agree without a failure returns, and with one a single process keeps the exception") {
  REQUIRE_NOTHROW(cluster::agree(std::optional<cluster::Failure>{}));
  REQUIRE_NOTHROW(cluster::agree(std::exception_ptr{}));
  REQUIRE_THROWS_AS(cluster::agree(cluster::Failure{3, "episode 3: bad"}), cluster::AgreedError);
  REQUIRE(errorOf([] {
            cluster::agree(cluster::Failure{3, "episode 3: bad"});
          }) == "episode 3: bad");
  // Its type kept: an internal error stays one (exit code 3, not 1).
  const auto ptr = std::make_exception_ptr(std::logic_error("oops"));
  REQUIRE_THROWS_AS(cluster::agree(ptr, 0), std::logic_error);
  REQUIRE(cluster::failureOf(ptr, 7).message == "oops");
  REQUIRE(cluster::failureOf(ptr, 7).order == 7);
}

TEST_CASE("cluster: every index in exactly one rank's share") {
  for (int ranks : {1, 2, 3, 7}) {
    std::vector<int> seen(20, 0);
    for (int r = 0; r < ranks; ++r) {
      for (long long i : cluster::shareOf(20, r, ranks)) {
        REQUIRE(i % ranks == r);
        ++seen[static_cast<std::size_t>(i)];
      }
    }
    for (int s : seen) REQUIRE(s == 1);
  }
  REQUIRE(cluster::shareOf(2, 2, 3).empty());
}

TEST_CASE("cluster: --shard I/N, counted from 0, with one-line errors") {
  REQUIRE(cluster::parseShard("0/1").index == 0);
  REQUIRE(cluster::parseShard("2/4").index == 2);
  REQUIRE(cluster::parseShard("2/4").count == 4);
  REQUIRE(cluster::shardText(cluster::parseShard("3/8")) == "3/8");
  for (const char* bad :
       {"", "1", "4/4", "-1/3", "1/0", "a/b", "1/2/3", "1 /2", "9999999/99999999"}) {
    INFO(bad);
    REQUIRE(errorOf([&] { cluster::parseShard(bad); }).rfind("--shard: expected I/N", 0) == 0);
  }
}
