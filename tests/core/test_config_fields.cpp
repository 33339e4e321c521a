// Integer config fields as one table: ranges, reading, writing, and errors at the field the
// file set.
#include <catch2/catch.hpp>

#include "core/config_fields.h"
#include "core/error.h"

namespace {

struct Sizes {
  int dim = 8, heads = 2;
};
constexpr fsd::IntField<Sizes> kSizes[] = {{"dim", &Sizes::dim, 2, 64},
                                           {"heads", &Sizes::heads, 1, 8}};

std::optional<fsd::ConfigProblem> problem(const Sizes& s) {
  if (auto p = fsd::rangeProblem(s, kSizes)) return p;
  if (s.dim % s.heads)
    return fsd::ConfigProblem{"heads", "a divisor of dim", s.heads, "dim", "a multiple of heads"};
  return std::nullopt;
}

std::string readError(const std::string& text) {
  const auto doc = fsd::json::parse(text, "s.json");
  fsd::json::ObjectReader r("s.json", doc, "/sizes");
  Sizes s;
  try {
    fsd::readIntFields(r, s, kSizes);
    if (const auto p = problem(s)) fsd::failAtProblem(r, *p);
  } catch (const fsd::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("Integer config fields: ranges, read, write", "[core][config]") {
  Sizes s;
  s.heads = 9;
  REQUIRE(problem(s)->field == "heads");
  REQUIRE(problem(s)->expected == "an integer from 1 to 8");
  REQUIRE_THROWS_WITH(fsd::throwConfigProblem("model", *problem(s)),
                      "model: heads: expected an integer from 1 to 8, got 9");
  fsd::json::Json out = fsd::json::Json::object();
  fsd::writeIntFields(out, Sizes{}, kSizes);
  REQUIRE(out.dump() == "{\"dim\":8,\"heads\":2}");
  REQUIRE(readError("{\"heads\": 0}") ==
          "s.json: /sizes/heads: expected an integer from 1 to 8, got 0");
  // A conflict is reported at the field the file set.
  REQUIRE(readError("{\"heads\": 3}") == "s.json: /sizes/heads: expected a divisor of dim, got 3");
  REQUIRE(readError("{\"dim\": 9}") == "s.json: /sizes/dim: expected a multiple of heads, got 9");
  REQUIRE(readError("{\"dim\": 9, \"heads\": 2}") ==
          "s.json: /sizes/heads: expected a divisor of dim, got 2");
  // A problem of a nested object is left to that object's reader.
  const auto doc = fsd::json::parse("{}", "s.json");
  fsd::json::ObjectReader r("s.json", doc, "");
  fsd::failAtProblem(r, {"inner/steps", "x", 1, "", ""});
}
