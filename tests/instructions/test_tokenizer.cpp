#include <catch2/catch.hpp>
#include <cmath>

#include "core/error.h"
#include "instructions/tokenizer.h"

using fsd::instructions::Tokenizer;

namespace {
const std::vector<std::string> kTraining = {
    "Rise to about 30 metres and fly straight ahead until you reach the two grey buildings with "
    "many black windows, then turn left.",
    "Keep going past the red cylindrical tower and stop in front of the grey pagoda-shaped "
    "building with louvered windows.",
    "Turn right at the grey building and stop."};
}

TEST_CASE("text is lower-cased and split into words, numbers and clause punctuation",
          "[tokenizer]") {
  CHECK(Tokenizer::split("Turn LEFT, then stop.") ==
        std::vector<std::string>{"turn", "left", ",", "then", "stop", "."});
  CHECK(Tokenizer::split("the pagoda-shaped building's roof") ==
        std::vector<std::string>{"the", "pagoda-shaped", "building's", "roof"});
  CHECK(Tokenizer::split("climb 30m, then 2.5 km or 1,000 m!") ==
        std::vector<std::string>{"climb", "30", "m", ",", "then", "2.5", "km", "or", "1000", "m"});
  CHECK(Tokenizer::split("  \"quoted\" (and) -dash- ") ==
        std::vector<std::string>{"quoted", "and", "dash"});
  CHECK(Tokenizer::split("").empty());
}

TEST_CASE("the vocabulary is deterministic: specials, then by count, ties alphabetical",
          "[tokenizer]") {
  const Tokenizer a = Tokenizer::build(kTraining);
  const Tokenizer b = Tokenizer::build(kTraining);
  CHECK(a.toJson() == b.toJson());
  CHECK(a.token(0) == "<pad>");
  CHECK(a.token(Tokenizer::kUnk) == "<unk>");
  CHECK(a.token(5) == "the");  // the most frequent word
  CHECK(a.id("grey") < a.id("pagoda-shaped"));
}

TEST_CASE("an unseen sentence encodes: unknown words and numbers get their tokens", "[tokenizer]") {
  const Tokenizer tok = Tokenizer::build(kTraining);
  const auto ids = tok.encode("Fly past the Purple dome at 45 metres", true);
  REQUIRE(ids.size() == 10);
  CHECK(ids.front() == Tokenizer::kBos);
  CHECK(ids.back() == Tokenizer::kEos);
  CHECK(ids[1] == tok.id("fly"));    // seen in training
  CHECK(ids[4] == Tokenizer::kUnk);  // "purple" never was
  CHECK(ids[7] == Tokenizer::kNum);  // nor was 45
  CHECK(tok.decode(tok.encode("Turn left, then stop.")) == "turn left, then stop.");
  CHECK(tok.id("45") == Tokenizer::kNum);
  CHECK(tok.id("30") != Tokenizer::kNum);
  CHECK(tok.id("purple") == Tokenizer::kUnk);
}

TEST_CASE("min_count and max_size cut the vocabulary", "[tokenizer]") {
  Tokenizer::Config cfg;
  cfg.min_count = 2;
  const Tokenizer tok = Tokenizer::build(kTraining, cfg);
  CHECK(tok.id("grey") != Tokenizer::kUnk);
  CHECK(tok.id("louvered") == Tokenizer::kUnk);
  cfg.min_count = 1;
  cfg.max_size = 8;
  CHECK(Tokenizer::build(kTraining, cfg).size() == 8);
}

TEST_CASE("the vocabulary file round-trips and bad files get one-line errors", "[tokenizer]") {
  const Tokenizer tok = Tokenizer::build(kTraining);
  const Tokenizer back = Tokenizer::fromJson(tok.toJson(), "v.json");
  CHECK(back.toJson() == tok.toJson());
  CHECK(back.encode("stop at the grey pagoda-shaped building") ==
        tok.encode("stop at the grey pagoda-shaped building"));
  auto err = [](const std::string& text) {
    try {
      Tokenizer::fromJson(text, "v.json");
    } catch (const fsd::Error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  CHECK(err(R"({"schema": "fsdvln.vocab/2", "tokens": []})") ==
        "v.json: /schema: expected \"fsdvln.vocab/1\", got \"fsdvln.vocab/2\"");
  CHECK(
      err(R"({"schema": "fsdvln.vocab/1", "tokens": ["<pad>", "<unk>", "<bos>", "<eos>", "x"]})") ==
      "v.json: /tokens/4: expected \"<num>\", got \"x\"");
  CHECK(err(R"({"schema": "fsdvln.vocab/1", "tokens": ["<pad>", "<unk>", "<bos>", "<eos>",)"
            R"( "<num>", "a", "a"]})") ==
        "v.json: /tokens/6: expected a token that appears once, got \"a\"");
  CHECK(err(R"({"schema": "fsdvln.vocab/1", "tokens": ["<pad>", "<unk>", "<bos>", "<eos>",)"
            R"( "<num>", 3]})") == "v.json: /tokens/5: expected a non-empty string, got 3");
}

TEST_CASE("Number tokens have values, words and specials none") {
  CHECK(Tokenizer::numberValue("30") == 30.0);
  CHECK(Tokenizer::numberValue("2.5") == 2.5);
  CHECK(Tokenizer::numberValue("1,000") == 1000.0);
  CHECK_FALSE(Tokenizer::numberValue("metres"));
  CHECK_FALSE(Tokenizer::numberValue("<num>"));
  CHECK_FALSE(Tokenizer::numberValue("3rd"));
  const Tokenizer t = Tokenizer::build({"climb to 20 metres then fly 35 metres"});
  const std::vector<double> v = t.tokenValues();
  REQUIRE(v.size() == t.size());
  CHECK(v[std::size_t(t.id("20"))] == 20.0);
  CHECK(v[std::size_t(t.id("35"))] == 35.0);
  CHECK(std::isnan(v[std::size_t(t.id("metres"))]));
  CHECK(std::isnan(v[std::size_t(Tokenizer::kNum)]));
}
