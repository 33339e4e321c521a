// The staging rules through the command, as a user meets them: `play --out DIR --force`.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "run_within.h"

namespace fs = std::filesystem;
using fsd::test::countLines;
using fsd::test::runFsdvlnWithin;
using fsd::test::sourcePath;

namespace {

std::string playInto(const fs::path& out, const std::string& flags = "") {
  return "play " + sourcePath("scenarios/collision.json") + " --quiet --out " + out.string() +
         flags;
}

}  // namespace

TEST_CASE("play --force replaces no folder that only has a file called trajectory.json",
          "[cli][staging][gl]") {
  const fsd::test::TempDir dir("cli-force-marker");
  const fs::path out = dir.path() / "run";
  fs::create_directories(out);
  std::ofstream(out / "trajectory.json") << "{}";
  std::ofstream(out / "notes.txt") << "mine";
  const auto r = runFsdvlnWithin(120, playInto(out, " --force"));
  INFO(r.err);
  CHECK(r.exit_code == 1);
  CHECK(countLines(r.err) == 1);
  CHECK(r.err.find("fsdvln: error: " + out.string() +
                   ": expected a run dump (with trajectory.json of schema fsdvln.trajectory/1)") ==
        0);
  CHECK(fsd::test::slurp(out / "notes.txt") == "mine");
  CHECK(fsd::test::slurp(out / "trajectory.json") == "{}");
}

TEST_CASE("play --force over a real dump keeps a file the dump did not write",
          "[cli][staging][gl]") {
  const fsd::test::TempDir dir("cli-force-extra");
  const fs::path out = dir.path() / "run";
  REQUIRE(runFsdvlnWithin(120, playInto(out)).exit_code == 0);
  std::ofstream(out / "notes.txt") << "mine";
  const auto r = runFsdvlnWithin(120, playInto(out, " --force"));
  INFO(r.err);
  CHECK(r.exit_code == 1);
  CHECK(r.err == "fsdvln: error: " + out.string() +
                     ": expected a run dump to replace, got one with notes.txt, which a run dump "
                     "does not write; --force deletes only what the command writes: move it "
                     "away\n");
  CHECK(fsd::test::slurp(out / "notes.txt") == "mine");
  // Without the stranger, the dump is replaced as before.
  fs::remove(out / "notes.txt");
  CHECK(runFsdvlnWithin(120, playInto(out, " --force")).exit_code == 0);
  CHECK(fs::exists(out / "trajectory.json"));
}

TEST_CASE("play removes the staging folder a killed play left for the same --out",
          "[cli][staging][gl]") {
  const fsd::test::TempDir dir("cli-stale");
  // No process has this pid (pid_max is at most 2^22): the run that made it is gone.
  const fs::path stale = dir.path() / ".run.partial-999999999";
  fs::create_directories(stale / "frames");
  std::ofstream(stale / "frames" / "0000.png") << "half";
  const auto r = runFsdvlnWithin(120, playInto(dir.path() / "run"));
  INFO(r.err);
  CHECK(r.exit_code == 0);
  CHECK_FALSE(fs::exists(stale));
  CHECK(fs::exists(dir.path() / "run" / "trajectory.json"));
}
