// sim/episode_bytes.h over core/bytes.h: what ranks send each other must come back exactly,
// every field, the numbers bit for bit (a text round trip would wrap a yaw or round a digit).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "sim/episode_bytes.h"

using namespace fsd;

namespace {

bool sameBits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

void checkSame(const sim::FilePose& a, const sim::FilePose& b) {
  CHECK(sameBits(a.position.x, b.position.x));
  CHECK(sameBits(a.position.y, b.position.y));
  CHECK(sameBits(a.position.z, b.position.z));
  CHECK(sameBits(a.yaw_deg, b.yaw_deg));
}

}  // namespace

TEST_CASE("an episode as bytes comes back exactly, every field", "[sim][episode]") {
  sim::Episode e;
  e.episode_id = "canyon-000007";
  e.world = "../worlds/downtown.json";
  e.world_path = "/data/worlds/downtown.json";
  e.instruction = "Fly up the street, \"quoted\"\nand stop by the red tower.";
  e.start = {{0.1 + 0.2, -1e-300, 31}, 370.25};  // an unwrapped yaw stays as it is
  e.goal = {{std::nextafter(5.0, 6.0), -7.5, 13}, 17.5};
  e.split = "canyon";
  e.reference_path = {e.start, {{1, 2, 3}, -179.9}};
  e.reference_actions = {sim::Action::Forward9, sim::Action::TurnLeft, sim::Action::Stop};
  e.landmarks = {"c01", ""};
  e.clauses = {{"fly up", 0, 1, {}}, {"stop", 2, 2, {}}};
  e.clauses[1].extras.fields = {{"note", "\"x\""}};
  e.max_steps = 42;
  e.extras.fields = {{"family", "\"canyon\""}, {"site", "{\"a\":[1,2]}"}};

  sim::Episode none;  // no split, nothing optional
  none.episode_id = "e";

  ByteWriter out;
  sim::putEpisode(out, e);
  sim::putEpisode(out, none);
  out.put(std::numeric_limits<double>::quiet_NaN()).put(-0.0).put(true).put<std::uint64_t>(7);
  const std::string bytes = out.take();

  ByteReader in(bytes);
  const sim::Episode a = sim::getEpisode(in);
  const sim::Episode b = sim::getEpisode(in);
  CHECK(a.episode_id == e.episode_id);
  CHECK(a.world == e.world);
  CHECK(a.world_path == e.world_path);
  CHECK(a.instruction == e.instruction);
  checkSame(a.start, e.start);
  CHECK(sameBits(a.goal.position.x, e.goal.position.x));
  CHECK(sameBits(a.goal.radius_m, e.goal.radius_m));
  CHECK(a.split == e.split);
  REQUIRE(a.reference_path.size() == 2);
  for (std::size_t i = 0; i < 2; ++i) checkSame(a.reference_path[i], e.reference_path[i]);
  CHECK(a.reference_actions == e.reference_actions);
  CHECK(a.landmarks == e.landmarks);
  REQUIRE(a.clauses.size() == 2);
  CHECK(a.clauses[1].text == "stop");
  CHECK(a.clauses[1].first == 2);
  CHECK(a.clauses[1].extras.fields == e.clauses[1].extras.fields);
  CHECK(a.max_steps == 42);
  CHECK(a.extras.fields == e.extras.fields);
  // Written as a file, the two are the same line.
  CHECK(sim::episodeToJson(a) == sim::episodeToJson(e));

  CHECK(b.episode_id == "e");
  CHECK_FALSE(b.split.has_value());
  CHECK(b.reference_path.empty());
  CHECK(std::isnan(in.get<double>()));
  const double negativeZero = in.get<double>();
  CHECK(std::signbit(negativeZero));
  CHECK(in.get<bool>());
  CHECK(in.get<std::uint64_t>() == 7);
  CHECK(in.done());
  // The two ends disagreeing is a bug, never a read past the end.
  CHECK_THROWS_AS(in.get<int>(), std::logic_error);
  ByteReader cut(bytes.substr(0, 20));
  CHECK_THROWS_AS(sim::getEpisode(cut), std::logic_error);
}
