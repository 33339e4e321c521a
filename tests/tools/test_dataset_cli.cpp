#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "run_command.h"

using fsd::test::countLines;
using fsd::test::runFsdvln;

namespace fs = std::filesystem;

namespace {

// Two small generated cities (one of the unseen style) in a fresh folder.
fs::path scratch() {
  static const fsd::test::TempDir folder("dataset-cli");
  static const fs::path dir = [] {
    const fs::path d = folder.path();
    for (const char* style : {"village", "harbor"}) {
      const auto r =
          runFsdvln(std::string("world generate --style ") + style + " --seed 4 --size 300 --out " +
                    (d / (std::string(style) + ".json")).string());
      REQUIRE(r.exit_code == 0);
    }
    return d;
  }();
  return dir;
}

std::string worldsArg() {
  return "--worlds " + (scratch() / "village.json").string() + " " +
         (scratch() / "harbor.json").string();
}

}  // namespace

TEST_CASE("dataset build, verify and stats end to end", "[cli][dataset]") {
  const fs::path out = scratch() / "ds";
  const auto b =
      runFsdvln("dataset build " + worldsArg() + " --episodes 30 --seed 2 --out " + out.string());
  INFO(b.err);
  REQUIRE(b.exit_code == 0);
  CHECK(b.out.find("24 train, 3 val_seen, 3 val_unseen episodes") != std::string::npos);
  CHECK(b.err.find("ep/s") != std::string::npos);  // the progress bar
  CHECK(b.err.find("ETA") != std::string::npos);
  CHECK(fs::exists(out / "worlds" / "harbor.json"));

  const auto v = runFsdvln("dataset verify " + out.string());
  INFO(v.out);
  CHECK(v.exit_code == 0);
  // split, episodes, SR %, collisions, mismatches, ...
  std::istringstream rows(v.out.substr(v.out.find("val_unseen")));
  std::string split, sr;
  long long episodes = -1, collisions = -1, mismatches = -1;
  rows >> split >> episodes >> sr >> collisions >> mismatches;
  CHECK(episodes == 3);
  CHECK(sr == "100.00");
  CHECK(collisions == 0);
  CHECK(mismatches == 0);

  const fs::path png = scratch() / "stats.png";
  const auto s = runFsdvln("dataset stats " + out.string() + " --out " + png.string());
  CHECK(s.exit_code == 0);
  CHECK(s.out.find("episodes: 30 (train 24, val_seen 3, val_unseen 3)") != std::string::npos);
  CHECK(s.out.find("trajectory length (Figure 3a):") != std::string::npos);
  CHECK(fs::file_size(png) > 1000);

  // The same command into a second folder gives the same bytes.
  const fs::path again = scratch() / "ds2";
  REQUIRE(runFsdvln("dataset build " + worldsArg() +
                    " --episodes 30 --seed 2 --quiet --threads 1 --out " + again.string())
              .exit_code == 0);
  for (const char* f : {"train.jsonl", "val_unseen.jsonl", "manifest.json", "vocab.json"}) {
    CHECK(fsd::test::slurp(out / f) == fsd::test::slurp(again / f));
  }
}

TEST_CASE("dataset commands refuse bad inputs with one line", "[cli][dataset]") {
  auto oneLine = [](const fsd::test::CommandResult& r, const std::string& message) {
    INFO(r.err);
    CHECK(r.exit_code != 0);
    CHECK(countLines(r.err) == 1);
    CHECK(r.err.find("fsdvln: error: " + message) == 0);
  };
  const fs::path out = scratch() / "bad";
  oneLine(runFsdvln("dataset build --worlds /nope.json --episodes 5 --out " + out.string()),
          "/nope.json: cannot open");
  oneLine(runFsdvln("dataset build " + worldsArg() + " --unseen-style moon --out " + out.string()),
          "--unseen-style: expected one of");
  // An empty folder may be written; one with something in it only with --force.
  fs::create_directories(out);
  std::ofstream(out / "notes.txt") << "mine";
  oneLine(runFsdvln("dataset build " + worldsArg() + " --episodes 5 --out " + out.string()),
          out.string() + ": already exists (use --force to replace it)");
  oneLine(runFsdvln("dataset verify " + (scratch() / "missing").string()),
          (scratch() / "missing").string());
  oneLine(runFsdvln("dataset stats " + (scratch() / "missing").string()),
          (scratch() / "missing").string());
  CHECK_FALSE(fs::exists(scratch() / "missing"));
}
