// End-to-end: what the command does with hostile or careless flags (issue 20). A bad flag value
// is one line naming the flag and exit 2, with nothing written; several outputs are all or none;
// what came from a file or the input is printed escaped.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "run_command.h"

namespace fs = std::filesystem;
using fsd::test::countLines;
using fsd::test::exampleWorld;
using fsd::test::runFsdvln;
using fsd::test::sourcePath;
using fsd::test::TempDir;

namespace {

bool isEmptyFolder(const fs::path& dir) {
  return fs::is_directory(dir) && fs::directory_iterator(dir) == fs::directory_iterator();
}

struct BadFlag {
  std::string args;  // OUT stands for a path in a fresh folder, which must stay empty
  std::string flag;  // what the error line starts with
  std::string input = "";
};

std::string replaceOut(std::string args, const std::string& out) {
  for (std::size_t at = args.find("OUT"); at != std::string::npos; at = args.find("OUT", at)) {
    args.replace(at, 3, out);
    at += out.size();
  }
  return args;
}

}  // namespace

TEST_CASE("a bad flag value exits 2 with one line naming the flag, and writes nothing", "[cli]") {
  const std::string demo = " --world " + exampleWorld("demo");
  const std::string park = " --worlds " + exampleWorld("park");
  const std::string episodes = " --episode " + sourcePath("scenarios/figure4.jsonl");
  const std::string sim = "sim run" + demo + " --start 0,-40,10,90 --actions stop";
  const std::string render = "world render" + demo + " --pose 0,-60,20,90 --out OUT/r.png";
  const std::string fly = "fly" + demo + " --out OUT/pictures";
  const std::vector<BadFlag> cases = {
      // Values a library or the tools refused with exit 1, or that were taken as they came.
      {"sim run" + demo + " --start 1,2 --actions stop", "--start"},
      {sim + " --goal 1,2", "--goal"},
      {"sim run" + demo + " --start 0,0,10,0 --actions forward_9,jump", "--actions"},
      {sim + " --metrics vln", "--metrics"},
      {"sim run --start 0,0,10,0 --actions stop", "sim run: expected --world FILE"},
      {"world generate --style park --seed 1 --size 1e999 --out OUT/g.json", "--size"},
      {"world generate --style park --seed 1 --size 50 --out OUT/g.json", "--size"},
      {"world generate --style suburb --seed 1 --out OUT/g.json", "--style"},
      {render + " --fov 500", "--fov"},
      {render + " --pitch nan", "--pitch"},
      {render + " --max-range inf", "--max-range"},
      {render + " --max-range -1", "--max-range"},
      {render + " --size 0x3", "--size"},
      {"world octomap" + demo + " --out OUT/d.bt --resolution nan", "--resolution"},
      {"world octomap" + demo + " --out OUT/d.bt --resolution 1e-300", "--resolution"},
      {"world octomap" + demo + " --out OUT/d.bt --resolution 0.001", "--resolution"},
      {"play " + sourcePath("scenarios/demo.json") + " --out OUT/run --metrics nasa", "--metrics"},
      {"dataset build" + park + " --out OUT/ds --threads 0", "--threads"},
      {"dataset build" + park + " --out OUT/ds --episodes 0", "--episodes"},
      {"dataset build" + park + " --out OUT/ds --episodes 99999999999999999999", "--episodes"},
      {"dataset build" + park + " --out OUT/ds --unseen-style moon", "--unseen-style"},
      {"dataset build" + park + " --out OUT/ds --val-seen-fraction 0.9 --val-unseen-fraction 0.5",
       "--val-seen-fraction"},
      {"dataset build" + park + " --out OUT/ds --val-unseen-fraction nan", "--val-unseen-fraction"},
      {"dataset verify OUT/none --threads 0", "--threads"},
      {"dataset verify OUT/none --split moon", "--split"},
      {fly + " --start 0,-110", "--start", "quit\n"},
      // Seeds: "-1" was wrapped to 18446744073709551615, and 2^64 read as it.
      {"world generate --style park --seed -1 --out OUT/g.json", "--seed"},
      {"world generate --style park --seed 18446744073709551616 --out OUT/g.json", "--seed"},
      {"dataset build" + park + " --out OUT/ds --episodes 3 --seed -1", "--seed"},
      // A value left out: the next flag was taken for it ("--quiet" read as a world file).
      {"dataset build --worlds --quiet --out OUT/ds", "--worlds"},
      {"play " + sourcePath("scenarios/demo.json") + " --out --force", "--out"},
      // Numbers a file would refuse: a goal radius must be finite and > 0, like episode files'.
      {sim + " --goal 0,-10,10 --radius -5", "--radius"},
      {sim + " --goal 0,-10,10 --radius 0", "--radius"},
      {sim + " --goal 0,-10,10 --radius nan", "--radius"},
      {"sim run" + episodes + " --radius inf", "--radius"},
      {"sim run" + episodes + " --index -1", "--index"},
      {fly + " --warn nan", "--warn", "quit\n"},
      {fly + " --warn 0", "--warn", "quit\n"},
      // Flags that were ignored without a word, for want of the flag they go with.
      {sim + " --radius 5", "--radius"},
      {sim + " --index 1", "--index"},
      {"world map" + demo + " --out OUT/m.png --index 1", "--index"},
  };
  for (const BadFlag& c : cases) {
    const TempDir dir("bad-flag");
    const std::string args = replaceOut(c.args, dir.str());
    INFO(args);
    const auto r = runFsdvln(args, c.input, 60);
    INFO(r.err);
    CHECK(r.exit_code == 2);
    CHECK(r.err.rfind("fsdvln: error: " + c.flag, 0) == 0);
    CHECK(countLines(r.err) == 1);
    CHECK(r.out.empty());
    CHECK(isEmptyFolder(dir.path()));
  }
}

TEST_CASE("fly: a picture folder that cannot be made is one error line, and the flight goes on",
          "[cli]") {
  const TempDir dir("fly-out");
  const std::string file = dir / "a-file";
  std::ofstream(file) << "not a folder";
  for (const std::string& out : {file, file + "/pictures", std::string("/proc/fsdvln-pictures")}) {
    INFO(out);
    const auto r = runFsdvln(
        "fly --world " + exampleWorld("demo") + " --start 0,-110,2,90 --out '" + out + "'",
        "snap\nr\nmap\nstatus\nquit\n", 60);
    INFO(r.err);
    CHECK(r.exit_code == 0);
    CHECK(r.err.find("error: " + out + ": cannot make the picture folder") == 0);
    CHECK(countLines(r.err) == 2);  // snap and map, one line each
    CHECK(r.out.find("step 1 ascend: (0.0, -110.0, 5.0)") != std::string::npos);
    CHECK(r.out.find("pose (0.0, -110.0, 5.0)") != std::string::npos);
    CHECK(r.out.find("bye") != std::string::npos);
  }
  CHECK(fsd::test::slurp(file) == "not a folder");
}

TEST_CASE("fly cuts and escapes what it echoes of a 10 MB input line", "[cli]") {
  const std::string line = std::string(10'000'000, 'w') + "\x1b[31m";
  const auto r = runFsdvln("fly --world " + exampleWorld("demo"), line + "\nquit\n", 60);
  CHECK(r.exit_code == 0);
  CHECK(r.out.size() + r.err.size() < 5000);
  CHECK(r.err.find("error: unknown command 'www") == 0);
  CHECK(r.err.find("\\x1b[31m' (type help)") != std::string::npos);
  CHECK(r.err.find('\x1b') == std::string::npos);
  CHECK(r.out.find("bye") != std::string::npos);
}

TEST_CASE("world render writes all its images or none", "[cli]") {
  const TempDir dir("render-outputs");
  const std::string base =
      "world render --world " + exampleWorld("demo") + " --pose 0,-60,20,90 --size 32x32";
  const std::string file = dir / "a-file";
  std::ofstream(file) << "x";
  const std::vector<std::string> bad = {
      " --out " + dir / "r.png" + " --depth /nonexistent/d.png",
      " --out " + dir / "r.png" + " --depth-mm " + file + "/mm.png",
      " --out " + dir / "r.png" + " --depth " + dir / "d.png" + " --depth-mm " + dir.str(),
  };
  for (const std::string& outputs : bad) {
    INFO(outputs);
    const auto r = runFsdvln(base + outputs, "", 60);
    CHECK(r.exit_code == 1);
    CHECK(countLines(r.err) == 1);
    CHECK(r.err.find(": cannot write: ") != std::string::npos);
    // Nothing but the file that was there: no image, no temporary.
    std::vector<std::string> left;
    for (const auto& e : fs::directory_iterator(dir.path())) {
      left.push_back(e.path().filename().string());
    }
    CHECK(left == std::vector<std::string>{"a-file"});
  }
  const auto same = runFsdvln(base + " --out " + dir / "r.png" + " --depth " + dir / "./r.png");
  CHECK(same.exit_code == 2);
  CHECK(same.err.rfind("fsdvln: error: --depth: the same file as --out", 0) == 0);
  CHECK_FALSE(fs::exists(dir / "r.png"));
}

TEST_CASE("ids and names from a world file are printed escaped", "[cli]") {
  const TempDir dir("hostile-ids");
  const std::string world = dir / "evil.json";
  std::ofstream(world) << R"({"schema": "fsdvln.world/1", "name": "evil\u001b[2J", "buildings": [
      {"id": "b1\nfsdvln: error: forged", "shape": "box", "center": [30, 0], "size": [10, 10],
       "height": 20, "tags": ["landmark"], "name": "\u001b[31mtower"},
      {"id": "b2\u001b]0;title\u0007", "shape": "box", "center": [-30, 0], "size": [10, 10],
       "height": 20}]})";
  const auto info = runFsdvln("world info " + world);
  CHECK(info.exit_code == 0);
  CHECK(info.out.find("\nfsdvln: error: forged") == std::string::npos);
  CHECK(info.out.find("  b1\\nfsdvln: error: forged at (30.0, 0.0): ") != std::string::npos);
  CHECK(info.out.find('\x1b') == std::string::npos);

  const auto fly = runFsdvln("fly --world " + world + " --start 0,0,10,0", "status\nquit\n");
  CHECK(fly.exit_code == 0);
  CHECK(fly.out.find("\nfsdvln: error: forged") == std::string::npos);
  CHECK(fly.out.find("  b1\\nfsdvln: error: forged 25.0 m east: ") != std::string::npos);
  CHECK(fly.out.find("  b2\\x1b]0;title\\x07 25.0 m west: ") != std::string::npos);
  CHECK(fly.out.find('\x1b') == std::string::npos);
}
