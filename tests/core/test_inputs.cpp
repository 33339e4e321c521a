#include <sys/stat.h>

#include <catch2/catch.hpp>
#include <fstream>
#include <string>

#include "core/error.h"
#include "core/files.h"
#include "core/json_reader.h"
#include "support/error_of.h"
#include "support/support.h"

using fsd::test::errorOf;

TEST_CASE("only regular files are read", "[core][inputs]") {
  CHECK(errorOf([] { fsd::readTextFile("/dev/zero"); }) ==
        "/dev/zero: expected a file, got a character device");
  fsd::test::TempDir dir("core-fifo");
  const std::string fifo = dir / "pipe";
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  // A pipe with no writer would block the open for ever.
  CHECK(errorOf([&] { fsd::readTextFile(fifo); }) == fifo + ": expected a file, got a pipe");
  CHECK(errorOf([&] { fsd::readTextFile(dir / "missing.json"); }) ==
        dir / "missing.json" + ": cannot open: No such file or directory");
  std::ofstream(dir / "a.json") << "{}";
  CHECK(fsd::readTextFile(dir / "a.json") == "{}");
}

TEST_CASE("a key given twice is refused with its pointer", "[core][inputs]") {
  CHECK(errorOf([] { fsd::json::parse(R"({"schema": "a", "schema": "b"})", "w.json"); }) ==
        "w.json: /schema: expected each key once, got a second \"schema\"");
  CHECK(errorOf([] {
          fsd::json::parse(R"({"buildings": [{"id": "a"}, {"height": 1, "height": 2}]})", "w.json");
        }) == "w.json: /buildings/1/height: expected each key once, got a second \"height\"");
  // Equal keys in different objects are fine.
  CHECK_NOTHROW(
      fsd::json::parse(R"({"a": {"x": 1}, "b": {"x": 2}, "c": [{"x": 1}, {"x": 2}]})", "f"));
}

TEST_CASE("nesting deeper than the limit is refused, not a stack overflow", "[core][inputs]") {
  const std::size_t levels = 100000;
  const std::string deep = "{\"x\": " + std::string(levels, '[') + std::string(levels, ']') + "}";
  const std::string msg = errorOf([&] { fsd::json::parse(deep, "deep.json"); });
  CHECK(msg.rfind("deep.json: /x/0/0/0/.../0/0/0: expected at most 64 levels of nesting, got more",
                  0) == 0);
  std::string ok = std::string(fsd::json::kMaxJsonDepth - 1, '[') +
                   std::string(fsd::json::kMaxJsonDepth - 1, ']');
  CHECK_NOTHROW(fsd::json::parse(ok, "ok.json"));
}

TEST_CASE("printable escapes control characters and cuts long text", "[core][inputs]") {
  CHECK(fsd::printable("a\nfsdvln: error: forged\x1b[31m") == "a\\nfsdvln: error: forged\\x1b[31m");
  CHECK(fsd::printable("tab\there") == "tab\\there");
  CHECK(fsd::printable("plain UTF-8: caf\xc3\xa9") == "plain UTF-8: caf\xc3\xa9");
  const std::string big(1 << 20, 'x');
  const std::string cut = fsd::printable(big, 300);
  CHECK(cut.size() < 400);
  CHECK(cut.find("[... 1048276 bytes left out ...]") != std::string::npos);
}

TEST_CASE("the default warning sink stops after a cap and counts the rest", "[core][inputs]") {
  const std::size_t before = fsd::warningsDropped();
  for (std::size_t i = 0; i < fsd::kMaxWarningsShown + 10; ++i)
    fsd::warn("unknown field " + std::to_string(i));
  CHECK(fsd::warningsDropped() >= before + 10);
  // A sink (tests, the fly loop) sees every warning.
  int seen = 0;
  auto old = fsd::setWarningSink([&](const std::string&) { ++seen; });
  for (int i = 0; i < 100; ++i) fsd::warn("x");
  fsd::setWarningSink(old);
  CHECK(seen == 100);
}
