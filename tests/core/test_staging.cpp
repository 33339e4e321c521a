#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "core/error.h"
#include "core/files.h"
#include "core/staging.h"
#include "support/error_of.h"
#include "support/support.h"

namespace fs = std::filesystem;
using fsd::test::errorOf;

namespace {

const fsd::FolderKind kDump{"a run dump",
                            "trajectory.json",
                            "fsdvln.trajectory/1",
                            {"frames/*.png", "metrics.json", "montage.png"}};
const fsd::FolderKind kDataset{
    "a data set folder", "manifest.json", "fsdvln.manifest/1", {"train.jsonl", "worlds/*"}};
const std::string kTrajectory = "{\n\"schema\": \"fsdvln.trajectory/1\",\n\"steps\": []\n}\n";
const std::string kManifest = "{\"schema\": \"fsdvln.manifest/1\"}";

void put(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path) << text;
}

int entriesIn(const fs::path& dir) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) n += e.exists();
  return n;
}

// A pid no process has: above the kernel's largest (pid_max is at most 2^22).
constexpr const char* kDeadPid = "999999999";

}  // namespace

TEST_CASE("a staging folder appears only when committed", "[core][staging]") {
  fsd::test::TempDir dir("core-staging");
  const std::string out = dir / "run";
  {
    fsd::StagingFolder s(out, kDump, false);
    put(s.staging() + "/trajectory.json", kTrajectory);
    CHECK_FALSE(fs::exists(out));
  }  // not committed: nothing left
  CHECK_FALSE(fs::exists(out));
  CHECK(entriesIn(dir.path()) == 0);
  {
    fsd::StagingFolder s(out, kDump, false);
    put(s.staging() + "/trajectory.json", kTrajectory);
    s.commit();
  }
  CHECK(fsd::readTextFile(out + "/trajectory.json") == kTrajectory);
  CHECK(entriesIn(dir.path()) == 1);
}

TEST_CASE("the one --force rule", "[core][staging]") {
  fsd::test::TempDir dir("core-force");
  const std::string out = dir / "set";
  fs::create_directories(out);
  // An empty folder is fine without --force.
  { fsd::StagingFolder s(out, kDataset, false); }
  put(out + "/stale.txt", "old");
  CHECK(errorOf([&] { fsd::StagingFolder s(out, kDataset, false); }) ==
        out + ": already exists (use --force to replace it)");
  CHECK(errorOf([&] { fsd::StagingFolder s(out, kDataset, true); }) ==
        out +
            ": expected a data set folder (with manifest.json) to replace, got a folder that is "
            "not one");
  CHECK(fs::exists(out + "/stale.txt"));
  put(out + "/manifest.json", kManifest);
  put(out + "/train.jsonl", "");
  CHECK_THROWS_AS(fsd::StagingFolder(out, kDataset, true), fsd::Error);
  fs::remove(out + "/stale.txt");
  {
    fsd::StagingFolder s(out, kDataset, true);
    put(s.staging() + "/manifest.json", kManifest);
    // The folder is checked again when the new one is moved into place: a file put there
    // meanwhile stays, and so does the folder.
    put(out + "/stale.txt", "new");
    CHECK(errorOf([&] { s.commit(); }).find("got one with stale.txt") != std::string::npos);
  }
  CHECK(fsd::readTextFile(out + "/stale.txt") == "new");
  CHECK(fs::exists(out + "/train.jsonl"));
  fs::remove(out + "/stale.txt");
  {
    fsd::StagingFolder s(out, kDataset, true);
    put(s.staging() + "/manifest.json", "{\"schema\": \"fsdvln.manifest/1\", \"new\": 1}");
    s.commit();
  }
  CHECK_FALSE(fs::exists(out + "/train.jsonl"));
  CHECK(fsd::readTextFile(out + "/manifest.json").find("\"new\"") != std::string::npos);
  put(dir / "file", "x");
  CHECK(errorOf([&] { fsd::StagingFolder s(dir / "file", kDump, true); }) ==
        dir / "file" + ": expected a folder for a run dump, got a file");
  CHECK(errorOf([&] {
          fsd::StagingFolder s(dir / "no/such", kDump, true);
        }).find("does not exist") != std::string::npos);
}

TEST_CASE("replacing a folder needs its marker's schema, not only its name", "[core][staging]") {
  fsd::test::TempDir dir("core-force-schema");
  const std::string out = dir / "run";
  for (const std::string& marker :
       {std::string("{}"), std::string("not json"), std::string("{\"schema\": \"fsdvln.world/1\"}"),
        std::string("[\"fsdvln.trajectory/1\"]"),
        std::string("{\"x\": {\"schema\": "
                    "\"fsdvln.trajectory/1\"}}")}) {
    INFO(marker);
    put(out + "/trajectory.json", marker);
    put(out + "/frames/0000.png", "png");
    CHECK(errorOf([&] { fsd::StagingFolder s(out, kDump, true); }) ==
          out +
              ": expected a run dump (with trajectory.json of schema fsdvln.trajectory/1) to "
              "replace, got a folder whose trajectory.json is not one");
    CHECK(fs::exists(out + "/frames/0000.png"));
  }
  // The schema may come after other fields.
  put(out + "/trajectory.json", "{\"steps\": [[1, {}]], \"schema\": \"fsdvln.trajectory/1\"}");
  CHECK_NOTHROW(fsd::StagingFolder(out, kDump, true));
}

TEST_CASE("replacing a folder never deletes a file the writer does not write", "[core][staging]") {
  fsd::test::TempDir dir("core-force-extras");
  const std::string out = dir / "run";
  put(out + "/trajectory.json", kTrajectory);
  put(out + "/frames/0000.png", "png");
  put(out + "/metrics.json", "{}");
  CHECK_NOTHROW(fsd::StagingFolder(out, kDump, true));
  // What is made, and what the message names (a folder it does not know, as a whole).
  const std::pair<std::string, std::string> extras[] = {
      {"notes.txt", "notes.txt"},
      {"frames/notes.txt", "frames/notes.txt"},
      {"frames/.0001.png", "frames/.0001.png"},
      {"frames/sub/0002.png", "frames/sub/"},
      {"depth/0000.png", "depth/"},
      {".hidden", ".hidden"},
      {"trajectory.json.bak", "trajectory.json.bak"}};
  for (const auto& [extra, named] : extras) {
    INFO(extra);
    put(out + "/" + extra, "mine");
    const std::string msg = errorOf([&] { fsd::StagingFolder s(out, kDump, true); });
    CHECK(msg == out + ": expected a run dump to replace, got one with " + named +
                     ", which a run dump does not write; --force deletes only what the command "
                     "writes: move it away");
    CHECK(fs::exists(out + "/" + extra));
    fs::remove(out + "/" + extra);
    fs::remove_all(out + "/frames/sub");
    fs::remove_all(out + "/depth");
  }
  // Several: the first by name, and how many more.
  put(out + "/b.txt", "mine");
  put(out + "/a.txt", "mine");
  CHECK(errorOf([&] {
          fsd::StagingFolder s(out, kDump, true);
        }).find("got one with a.txt (and 1 more)") != std::string::npos);
  fs::remove(out + "/a.txt");
  fs::remove(out + "/b.txt");
  // A link is not something the writer makes, even to a file it would.
  fs::create_symlink(out + "/metrics.json", out + "/montage.png");
  CHECK(errorOf([&] { fsd::StagingFolder s(out, kDump, true); }).find("got one with montage.png") !=
        std::string::npos);
}

TEST_CASE("a target another process wrote meanwhile is refused, not replaced", "[core][staging]") {
  fsd::test::TempDir dir("core-race");
  const std::string out = dir / "run";
  fsd::StagingFolder mine(out, kDump, false);
  put(mine.staging() + "/trajectory.json", kTrajectory);
  // The other run: a process of its own, so that its staging folder is its own.
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    int code = 1;
    try {
      fsd::StagingFolder theirs(out, kDump, false);
      std::ofstream(theirs.staging() + "/trajectory.json") << "theirs";
      theirs.commit();
      code = 0;
    } catch (...) {
    }
    ::_exit(code);
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  REQUIRE(WIFEXITED(status));
  REQUIRE(WEXITSTATUS(status) == 0);
  CHECK(errorOf([&] { mine.commit(); }) ==
        out +
            ": already exists: another run wrote it while this one ran (use --force to "
            "replace it)");
  CHECK(fsd::readTextFile(out + "/trajectory.json") == "theirs");
  CHECK_FALSE(mine.committed());
}

TEST_CASE("an empty target made meanwhile is no obstacle", "[core][staging]") {
  fsd::test::TempDir dir("core-race-empty");
  const std::string out = dir / "run";
  fsd::StagingFolder s(out, kDump, false);
  put(s.staging() + "/trajectory.json", kTrajectory);
  fs::create_directory(out);
  s.commit();
  CHECK(fsd::readTextFile(out + "/trajectory.json") == kTrajectory);
}

TEST_CASE("staging folders of dead runs for the same target are removed", "[core][staging]") {
  fsd::test::TempDir dir("core-stale");
  const std::string dead = dir / (std::string(".run.partial-") + kDeadPid);
  const std::string dead_old = dead + ".old";
  // Our parent is alive: its folder may still be written.
  const std::string live = dir / (".run.partial-" + std::to_string(::getppid()));
  const std::string other = dir / (std::string(".other.partial-") + kDeadPid);
  const std::string not_ours = dir / ".run.partial-12x";
  for (const std::string& d : {dead, dead_old, live, other, not_ours}) {
    put(d + "/frames/0000.png", "png");
  }
  {
    fsd::StagingFolder s(dir / "run", kDump, false);
    put(s.staging() + "/trajectory.json", kTrajectory);
    s.commit();
  }
  CHECK_FALSE(fs::exists(dead));
  CHECK_FALSE(fs::exists(dead_old));
  CHECK(fs::exists(live));
  CHECK(fs::exists(other));
  CHECK(fs::exists(not_ours));
  CHECK(fs::exists(dir / "run/trajectory.json"));
}
