// `fsdvln table 1|4 --eval ROW=DIR` end to end: an evaluation made by `fsdvln eval` (as a Python
// evaluator would write it) as a row beside the flown ones in tableN.md, .csv and .json with that
// evaluation's numbers; bad flags (exit 2) and folders that do not fit (exit 1) write nothing;
// `--rows fsd --eval py=DIR` compares one external policy with fsd.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "run_command.h"

using fsd::test::runFsdvln;
using fsd::test::slurp;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The demo data set (train: 18 episodes, val_seen: 2) and an untrained model, made by the
// command, and the oracle's evaluations the tests read as external rows, made once.
const fs::path& scratch() {
  static const fs::path& dir = []() -> const fs::path& {
    const fs::path& d = fsd::test::demoScratch("table-eval-cli");
    for (const auto& [split, out] :
         {std::pair<std::string, std::string>{"train", "ev_train"}, {"val_seen", "ev_seen"}}) {
      const auto r = runFsdvln("eval --data " + (d / "ds" / (split + ".jsonl")).string() +
                               " --policy oracle --limit 3 --quiet --out " + (d / out).string());
      if (r.exit_code != 0) throw std::runtime_error("eval: " + r.err);
    }
    const auto r = runFsdvln("eval --data " + (d / "ds/train.jsonl").string() +
                             " --policy oracle --limit 3 --metrics aerialvln --quiet --out " +
                             (d / "ev_aerialvln").string());
    if (r.exit_code != 0) throw std::runtime_error("eval: " + r.err);
    return d;
  }();
  return dir;
}
std::string path(const std::string& rel) {
  return (scratch() / rel).string();
}
// Table 1 of the oracle row on train and val_seen, the first `limit` episodes, quietly.
std::string table1(const std::string& out, int limit = 3) {
  return "table 1 --data " + path("ds") + " --splits train,val_seen --rows oracle --limit " +
         std::to_string(limit) + " --quiet --out " + path(out);
}

}  // namespace

TEST_CASE("table 1 --eval: an eval folder as a row beside the flown ones, in md, csv and json",
          "[cli][eval][table]") {
  const auto r =
      runFsdvln(table1("t1") + " --eval py=" + path("ev_train") + " --eval py=" + path("ev_seen"));
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.err.empty());
  CHECK_THAT(r.out, Catch::Contains("| py (external) | 100.0 [43.9, 100.0] | 100.0 |"));
  CHECK_THAT(r.out, Catch::Contains("- py (external): external, no model; train: " +
                                    path("ev_train") + "/episodes.jsonl (sha256 "));
  CHECK_THAT(r.out, Catch::Contains("; val_seen: " + path("ev_seen") + "/episodes.jsonl"));
  CHECK(slurp(path("t1/table1.md")) == r.out);
  const std::string csv = slurp(path("t1/table1.csv"));
  CHECK_THAT(csv, Catch::Contains("\ntrain,py,oracle,external,,3,1.000000,0.438503,1.000000,"));
  CHECK_THAT(csv, Catch::Contains("\nval_seen,py,oracle,external,,2,"));
  const json doc = json::parse(slurp(path("t1/table1.json")));
  int found = 0;
  for (const json& row : doc["rows"]) {
    if (row["row"] != "py") continue;
    ++found;
    const std::string ev = row["split"] == "train" ? path("ev_train") : path("ev_seen");
    const json summary = json::parse(slurp(ev + "/summary.json"));
    CHECK(row["metrics"] == summary["metrics"]);
    CHECK(row["success_rate_ci95"] == summary["success_rate_ci95"]);
    CHECK(row["eval_dir"] == ev);
    CHECK(row["mode"] == "external");
  }
  CHECK(found == 2);
  CHECK_FALSE(fs::exists(path("t1/runs/train/py")));

  // A row that has a folder for one split only: dashes on the other, absent from the files.
  const auto one = runFsdvln(table1("t1one") + " --eval py=" + path("ev_seen"));
  REQUIRE(one.exit_code == 0);
  const std::string noFolder = "| py (external) | — | — | — | — | — | — | — |";
  CHECK_THAT(one.out, Catch::Contains(noFolder));
  CHECK_THAT(slurp(path("t1one/table1.csv")), !Catch::Contains("train,py,"));

  const auto help = runFsdvln("table 1 --help");
  CHECK_THAT(help.out, Catch::Contains("--eval"));
  CHECK_THAT(help.out, Catch::Contains("ROW=DIR"));
}

TEST_CASE("table --eval: a bad flag exits 2, a folder that does not fit exits 1, nothing written",
          "[cli][eval][table]") {
  struct Case {
    std::string args;
    int code;
    std::string message;
    int limit = 3;
  };
  const std::string train = path("ev_train") + "/episodes.jsonl";
  const std::vector<Case> cases = {
      {" --eval py", 2, "fsdvln: error: --eval: expected ROW=DIR, got \"py\""},
      {" --eval =" + path("ev_train"), 2, "--eval: expected ROW=DIR"},
      {" --eval py=" + path("ev_train"), 1,
       "fsdvln: error: " + train +
           ": 3 episodes, but the table compares the first 2 of train (use --limit 3)",
       2},
      {" --eval py=" + path("ev_aerialvln"), 1,
       path("ev_aerialvln") +
           "/episodes.jsonl:1: /metrics/convention: expected \"textbook\" (the table's "
           "--metrics), got \"aerialvln\""},
      {" --eval oracle=" + path("ev_train"), 1, "'oracle' is a row of Table 1"},
      {" --eval py=" + path("ev_train") + " --eval py=" + path("ev_train"), 1,
       "row py: two folders for train"},
      {" --eval py=" + path("nothing"), 1,
       "row py: " + path("nothing") + "/episodes.jsonl does not exist"},
      {" --eval py=" + path("ev_train") + " --rows oracle,py", 1,
       "an --eval row is always included"},
  };
  for (const Case& c : cases) {
    INFO(c.args);
    const auto r = runFsdvln(table1("bad", c.limit) + c.args);
    CHECK(r.exit_code == c.code);
    CHECK_THAT(r.err, Catch::Contains(c.message));
    CHECK(fsd::test::countLines(r.err) == 1);
    CHECK_FALSE(fs::exists(path("bad")));
  }
}

TEST_CASE("table 1 --rows fsd --eval py=DIR compares one external policy with fsd",
          "[gl][cli][eval][table]") {
  const auto r =
      runFsdvln("table 1 --data " + path("ds") + " --splits val_seen --rows fsd " +
                "--model fsd=" + path("m.safetensors") +
                " --limit 2 --quiet --eval py=" + path("ev_seen") + " --out " + path("t1fsd"));
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out, Catch::Contains("| fsd (lockstep) | "));
  CHECK_THAT(r.out, Catch::Contains("| py (external) | 100.0 [34.2, 100.0] |"));
  const std::string csv = slurp(path("t1fsd/table1.csv"));
  CHECK(fsd::test::countLines(csv) == 3);
  CHECK_THAT(csv, Catch::Contains("\nval_seen,fsd,fsd,lockstep,"));
  CHECK_THAT(csv, Catch::Contains("\nval_seen,py,oracle,external,,2,"));
}
