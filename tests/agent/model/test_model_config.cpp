// The agent config file: defaults, round trip with unknown fields kept, one-line errors.
#include <catch2/catch.hpp>

#include "agent/model/config.h"
#include "core/error.h"

using namespace fsd::agent::model;

namespace {

// Collects warnings for the duration of a test.
struct Warnings {
  std::vector<std::string> lines;
  Warnings() {
    fsd::setWarningSink([this](const std::string& w) { lines.push_back(w); });
  }
  ~Warnings() { fsd::setWarningSink(nullptr); }
};

std::string withSchema(const std::string& body) {
  return std::string("{\"schema\": \"") + kConfigSchema + "\"" + (body.empty() ? "" : ", ") + body +
         "}";
}

}  // namespace

TEST_CASE("Agent config: every field optional, defaults written back", "[model][config]") {
  const Config c = parseConfig(withSchema(""), "c.json");
  REQUIRE(c.slow.dim == 128);
  REQUIRE(c.slow.queries == 8);
  REQUIRE(c.slow.image_size == 96);
  REQUIRE(c.fast.blocks == 4);
  REQUIRE(c.fast.history == 8);
  REQUIRE(c.fast.horizon == 1);
  REQUIRE(c.fast.diffusion.sample_steps == 4);
  const std::string text = configJson(c);
  REQUIRE(text.rfind("{\n  \"schema\": \"fsdvln.agent_config/1\",\n", 0) == 0);
  REQUIRE(configJson(parseConfig(text, "again")) == text);
  const Config h = parseConfig(
      withSchema("\"fast\": {\"horizon\": 4, \"diffusion\": {\"sample_steps\": 8}}"), "c");
  REQUIRE(h.fast.horizon == 4);
  REQUIRE(h.fast.diffusion.sample_steps == 8);
  REQUIRE(h.fast.diffusion.train_steps == 1000);
}

TEST_CASE("Agent config: unknown fields kept, each with a warning", "[model][config]") {
  Warnings w;
  const Config c = parseConfig(
      withSchema("\"slow\": {\"dim\": 64, \"colour\": \"red\"}, \"fast\": {\"diffusion\": "
                 "{\"eta\": 0}}, \"note\": [1, 2]"),
      "c.json");
  REQUIRE(w.lines == std::vector<std::string>{"c.json: /slow/colour: unknown field, kept",
                                              "c.json: /fast/diffusion/eta: unknown field, kept",
                                              "c.json: /note: unknown field, kept"});
  const std::string text = configJson(c);
  REQUIRE(text.find("\"colour\":\"red\"") != std::string::npos);
  REQUIRE(text.find("\"eta\":0") != std::string::npos);
  REQUIRE(text.find("\"note\": [1,2]") != std::string::npos);
  REQUIRE(configJson(parseConfig(text, "again")) == text);
}

TEST_CASE("Agent config: impossible sizes are one-line errors naming file and field",
          "[model][config]") {
  auto error = [](const std::string& body) {
    try {
      parseConfig(withSchema(body), "c.json");
    } catch (const fsd::Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  REQUIRE(error("\"slow\": {\"heads\": 3}") ==
          "c.json: /slow/heads: expected a divisor of dim (128), got 3");
  // The conflict is reported at the field the file set.
  REQUIRE(error("\"slow\": {\"dim\": 130}") ==
          "c.json: /slow/dim: expected a multiple of heads (4), got 130");
  REQUIRE(error("\"slow\": {\"image_size\": 100}") ==
          "c.json: /slow/image_size: expected a multiple of patch (16), got 100");
  REQUIRE(error("\"slow\": {\"queries\": 0}") ==
          "c.json: /slow/queries: expected an integer from 1 to 64, got 0");
  REQUIRE(error("\"fast\": {\"horizon\": 3}") ==
          "c.json: /fast/horizon: expected 1, 2 or 4, got 3");
  REQUIRE(error("\"fast\": {\"blocks\": 1}") ==
          "c.json: /fast/blocks: expected an integer from 2 to 24, got 1");
  REQUIRE(error("\"fast\": {\"freq_dim\": 7}") ==
          "c.json: /fast/freq_dim: expected an even integer, got 7");
  REQUIRE(error("\"fast\": {\"diffusion\": {\"train_steps\": 3}}") ==
          "c.json: /fast/diffusion/train_steps: expected at least sample_steps (4), got 3");
  REQUIRE(error("\"fast\": {\"dim\": 2.5}") ==
          "c.json: /fast/dim: expected an integer from 8 to 1024, got 2.5");
  REQUIRE(error("\"slow\": 4") == "c.json: /slow: expected an object, got 4");
  REQUIRE_THROWS_WITH(
      parseConfig("{\"schema\": \"fsdvln.world/1\"}", "c.json"),
      "c.json: /schema: expected \"fsdvln.agent_config/1\", got \"fsdvln.world/1\"");
  REQUIRE_THROWS_WITH(parseConfig("{", "c.json"), Catch::StartsWith("c.json:1:2: "));
}
