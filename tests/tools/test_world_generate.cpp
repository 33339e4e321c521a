#include <catch2/catch.hpp>
#include <filesystem>

#include "core/files.h"
#include "run_command.h"
#include "worlds/generator.h"
#include "worlds/world_json.h"

using namespace fsd::worlds;

namespace {
World generate(Style style, std::uint64_t seed, double size) {
  GeneratorConfig c;
  c.style = style;
  c.seed = seed;
  c.size_m = size;
  return generateWorld(c);
}
}  // namespace

TEST_CASE("fsdvln world generate writes the generator's city and refuses bad options", "[cli]") {
  const fsd::test::TempDir dir("world-generate");
  const std::string out = dir / "city.json";
  auto ok =
      fsd::test::runFsdvln("world generate --style park --seed 5 --size 200 --out '" + out + "'");
  CHECK(ok.exit_code == 0);
  CHECK(fsd::test::countLines(ok.out) == 1);
  CHECK(ok.out.find("buildings") != std::string::npos);
  CHECK(fsd::readTextFile(out) == worldToJson(generate(Style::Park, 5, 200)));
  std::filesystem::remove(out);

  auto style = fsd::test::runFsdvln("world generate --style suburb --seed 5 --out '" + out + "'");
  CHECK(style.exit_code == 2);
  CHECK(style.err.find("downtown, industrial, park, village, harbor") != std::string::npos);
  auto size =
      fsd::test::runFsdvln("world generate --style park --seed 5 --size 50 --out '" + out + "'");
  CHECK(size.exit_code == 2);
  CHECK(size.err.find("--size: expected a number from 100 to 3000") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(out));
}
