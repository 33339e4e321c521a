#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/files.h"
#include "support/support.h"
#include "worlds/describe.h"
#include "worlds/footprint.h"
#include "worlds/generator.h"
#include "worlds/world_json.h"

using namespace fsd::worlds;

namespace {

const std::vector<std::uint64_t> kSeeds = {1, 2, 3, 42};

World generate(Style style, std::uint64_t seed, double size = 600) {
  GeneratorConfig c;
  c.style = style;
  c.seed = seed;
  c.size_m = size;
  return generateWorld(c);
}

std::string label(Style style, std::uint64_t seed, double size = 600) {
  return std::string(toString(style)) + " seed " + std::to_string(seed) + " size " +
         std::to_string(static_cast<int>(size));
}

// One world per style and seed, generated once for all the property tests below.
const std::vector<std::pair<std::string, World>>& cities() {
  static const std::vector<std::pair<std::string, World>> all = [] {
    std::vector<std::pair<std::string, World>> out;
    for (Style s : kAllStyles) {
      for (std::uint64_t seed : kSeeds) out.push_back({label(s, seed), generate(s, seed)});
    }
    return out;
  }();
  return all;
}

// The words that only harbor cities use (the README, "Generating cities").
const std::vector<std::string> kHarborOnlyTags = {"crane", "lighthouse", "quay", "warehouse"};

bool usesHarborWords(const World& w) {
  for (const Building& b : w.buildings) {
    if (b.windows == Windows::Fan) return true;
    for (const std::string& word : kHarborOnlyTags) {
      if (b.hasTag(word) || b.name == word) return true;
    }
  }
  return false;
}

}  // namespace

TEST_CASE("the same seed gives the same bytes, a different seed another city", "[generator]") {
  for (Style s : kAllStyles) {
    INFO(toString(s));
    const std::string a = worldToJson(generate(s, 7));
    CHECK(a == worldToJson(generate(s, 7)));
    CHECK(a != worldToJson(generate(s, 8)));
  }
}

TEST_CASE("generated cities carry name, seed, style, bounds and ids", "[generator]") {
  for (const auto& [name, w] : cities()) {
    INFO(name);
    CHECK(!w.name.empty());
    REQUIRE(w.seed.has_value());
    REQUIRE(w.style.has_value());
    CHECK(w.bounds_given);
    CHECK(w.bounds.min.x == -300);
    CHECK(w.bounds.max.y == 300);
    REQUIRE(!w.buildings.empty());
    CHECK(w.buildings.front().id == "b0001");
  }
  CHECK(generate(Style::Park, 11).seed == 11u);
  CHECK(generate(Style::Village, 11).style == Style::Village);
}

TEST_CASE("every generated city validates and survives a round trip unchanged", "[generator]") {
  for (const auto& [name, w] : cities()) {
    INFO(name);
    CHECK_NOTHROW(validateWorld(w, name));
    const std::string text = worldToJson(w);
    CHECK(worldToJson(parseWorld(text, name)) == text);
  }
}

TEST_CASE("buildings keep a 2 m margin from each other", "[generator]") {
  for (const auto& [name, w] : cities()) {
    INFO(name);
    std::vector<Footprint> prints;
    std::vector<Extent2> ext;
    for (const Building& b : w.buildings) {
      prints.push_back(footprintOf(b));
      ext.push_back(extentOf(prints.back()));
    }
    int close = 0;
    for (std::size_t i = 0; i < prints.size(); ++i) {
      for (std::size_t j = i + 1; j < prints.size(); ++j) {
        if (ext[j].min.x > ext[i].max.x + 2 || ext[i].min.x > ext[j].max.x + 2) continue;
        if (ext[j].min.y > ext[i].max.y + 2 || ext[i].min.y > ext[j].max.y + 2) continue;
        // A negative tolerance counts footprints less than 1.9 m apart as overlapping.
        if (footprintsOverlap(prints[i], prints[j], -1.9)) ++close;
      }
    }
    CHECK(close == 0);
  }
}

TEST_CASE("streets are at least 12 m wide and no building stands on one", "[generator]") {
  for (const auto& [name, w] : cities()) {
    INFO(name);
    REQUIRE(!w.streets.empty());
    int onStreet = 0;
    for (const Street& s : w.streets) {
      CHECK(s.width >= 12);
      const Footprint sf = streetFootprint(s);
      for (const Building& b : w.buildings) {
        if (footprintsOverlap(sf, footprintOf(b), -1.9)) ++onStreet;
      }
    }
    CHECK(onStreet == 0);
  }
}

TEST_CASE("streets reach across the city", "[generator]") {
  // Enough street to fly along: in total at least twice the city's side.
  for (const auto& [name, w] : cities()) {
    INFO(name);
    double total = 0;
    for (const Street& s : w.streets) total += norm(s.to - s.from);
    CHECK(total >= 1200);
  }
}

TEST_CASE("every city has at least 8 landmarks with distinct descriptions", "[generator]") {
  for (const auto& [name, w] : cities()) {
    INFO(name);
    std::set<std::string> phrases;
    std::size_t count = 0;
    for (const Building& b : w.buildings) {
      if (!b.isLandmark()) continue;
      ++count;
      INFO(describe(b));
      CHECK(phrases.insert(describe(b)).second);
    }
    CHECK(count >= 8);
  }
}

TEST_CASE("landmarks are spread: every inner point is within about 100 m of one", "[generator]") {
  for (const auto& [name, w] : cities()) {
    INFO(name);
    std::vector<Vec2> marks;
    for (const Building& b : w.buildings) {
      if (b.isLandmark()) marks.push_back(b.center);
    }
    double worst = 0;
    for (double x = -250; x <= 250; x += 10) {
      for (double y = -250; y <= 250; y += 10) {
        double best = 1e9;
        for (const Vec2& m : marks) best = std::min(best, norm(m - Vec2{x, y}));
        worst = std::max(worst, best);
      }
    }
    CHECK(worst <= 110);
  }
}

TEST_CASE("landmarks stand out: taller than most of their city", "[generator]") {
  for (const auto& [name, w] : cities()) {
    INFO(name);
    std::vector<double> heights;
    double landmarkSum = 0;
    int landmarks = 0;
    for (const Building& b : w.buildings) {
      heights.push_back(b.height);
      if (b.isLandmark()) {
        landmarkSum += b.height;
        ++landmarks;
      }
    }
    std::sort(heights.begin(), heights.end());
    CHECK(landmarkSum / landmarks > heights[heights.size() / 2]);
  }
}

TEST_CASE("each style has its own contents", "[generator]") {
  auto count = [](const World& w, auto pred) {
    return std::count_if(w.buildings.begin(), w.buildings.end(), pred);
  };
  for (std::uint64_t seed : kSeeds) {
    INFO("seed " << seed);
    const World d = generate(Style::Downtown, seed);
    CHECK(d.buildings.size() >= 250);
    CHECK(count(d, [](const Building& b) { return b.shape == Shape::Tiered; }) > 10);
    CHECK(count(d, [](const Building& b) { return b.roof == Roof::Spire; }) > 3);
    const World i = generate(Style::Industrial, seed);
    CHECK(count(i, [](const Building& b) {
            return b.hasTag("chimney") && b.name == "chimney" && b.shape == Shape::Cylinder &&
                   b.size.x <= 7;
          }) > 5);
    CHECK(count(i, [](const Building& b) {
            return b.hasTag("tank") && b.shape == Shape::Cylinder;
          }) > 5);
    CHECK(count(i, [](const Building& b) { return b.shape == Shape::LShape; }) > 3);
    const World p = generate(Style::Park, seed);
    CHECK(p.buildings.size() < d.buildings.size());
    CHECK(count(p, [](const Building& b) { return b.shape == Shape::Tree; }) > 40);
    CHECK(count(p, [](const Building& b) { return b.hasTag("pavilion"); }) > 0);
    const World v = generate(Style::Village, seed);
    CHECK(count(v, [](const Building& b) { return b.shape == Shape::House; }) > 100);
    const World h = generate(Style::Harbor, seed);
    CHECK(count(h, [](const Building& b) { return b.hasTag("crane") && b.shape == Shape::Box; }) >
          2);
    CHECK(count(h, [](const Building& b) {
            return b.hasTag("lighthouse") && b.shape == Shape::Cylinder;
          }) == 1);
    CHECK(count(h, [](const Building& b) { return b.hasTag("quay"); }) > 2);
    CHECK(count(h, [](const Building& b) { return b.hasTag("warehouse"); }) > 10);
    CHECK(count(h, [](const Building& b) { return b.windows == Windows::Fan; }) > 3);
  }
}

TEST_CASE("harbor's own words appear in no other style", "[generator]") {
  for (Style s : {Style::Downtown, Style::Industrial, Style::Park, Style::Village}) {
    for (std::uint64_t seed : {1, 2, 3, 4, 5, 6, 42, 1000}) {
      INFO(label(s, seed));
      const World w = generate(s, seed);
      CHECK_FALSE(usesHarborWords(w));
      const std::string text = worldToJson(w);
      CHECK(text.find("\"fan\"") == std::string::npos);
      for (const std::string& word : kHarborOnlyTags) CHECK(text.find(word) == std::string::npos);
    }
  }
  CHECK(usesHarborWords(generate(Style::Harbor, 1)));
}

TEST_CASE("small and large cities keep the guarantees", "[generator]") {
  for (Style s : kAllStyles) {
    for (std::uint64_t seed : {1, 2, 3}) {
      for (double size : {100.0, 170.0}) {
        INFO(label(s, seed, size));
        const World w = generate(s, seed, size);
        CHECK_NOTHROW(validateWorld(w, "w"));
        CHECK(w.bounds.max.x == size / 2);
        std::set<std::string> phrases;
        for (const Building& b : w.buildings) {
          if (b.isLandmark()) CHECK(phrases.insert(describe(b)).second);
        }
        CHECK(phrases.size() >= 8);
      }
    }
  }
  const World big = generate(Style::Downtown, 1, 1500);
  CHECK_NOTHROW(validateWorld(big, "big"));
  CHECK(big.buildings.size() > 1000);
}

TEST_CASE("the generator refuses sizes outside 100-3000 m", "[generator]") {
  GeneratorConfig c;
  c.size_m = 99;
  CHECK_THROWS_WITH(generateWorld(c), Catch::Contains("size") && Catch::Contains("100 to 3000"));
  c.size_m = 3001;
  CHECK_THROWS_AS(generateWorld(c), fsd::Error);
  c.size_m = std::nan("");
  CHECK_THROWS_AS(generateWorld(c), fsd::Error);
  c.size_m = 600;
  c.margin_m = 0;
  CHECK_THROWS_AS(generateWorld(c), fsd::Error);
}

TEST_CASE("the shipped examples regenerate byte for byte", "[generator]") {
  for (Style s : kAllStyles) {
    const std::string path = fsd::test::exampleWorld(std::string(toString(s)));
    INFO(path);
    const World shipped = loadWorld(path);
    REQUIRE(shipped.style == s);
    REQUIRE(shipped.seed.has_value());
    const double size = shipped.bounds.max.x - shipped.bounds.min.x;
    CHECK(worldToJson(generate(s, *shipped.seed, size)) == fsd::readTextFile(path));
  }
}
