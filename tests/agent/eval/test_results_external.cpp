// agent/eval/results_tables: rows read from evaluation folders made elsewhere (--eval ROW=DIR)
// beside the flown ones. An `fsdvln eval` folder gives exactly its own summary's numbers; every
// folder that does not fit (its episodes, their order, its convention, a malformed line, a row
// name taken) is one line before anything flies, and nothing is written.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "agent/eval/evaluation.h"
#include "agent/eval/results_tables.h"
#include "core/error.h"
#include "core/sha256.h"
#include "core/text.h"
#include "instructions/dataset.h"
#include "support/error_of.h"
#include "support/support.h"

using namespace fsd;
using namespace fsd::agent::eval;
using fsd::test::exampleWorld;
using fsd::test::folderFiles;
using fsd::test::slurp;
using fsd::test::TempDir;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using fsd::test::errorOf;

std::vector<std::string> linesOf(const std::string& file) {
  std::vector<std::string> lines;
  std::ifstream in(file);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}
void writeLines(const std::string& file, const std::vector<std::string>& lines) {
  std::ofstream out(file);
  for (const std::string& l : lines) out << l << "\n";
}

// A data set folder of two splits over the demo world, made once: val_seen is a data set's 18
// training episodes, every other one with a budget of 4 steps (so that the oracle fails there
// and the numbers are not all 0 or 1), val_unseen its 2 val_seen episodes.
const std::string& data() {
  static const TempDir folder("results-ext-data");
  static const std::string dir = [] {
    instructions::DatasetConfig c;
    c.worlds = {exampleWorld("demo")};
    c.episodes = 20;
    c.seed = 3;
    c.out = folder / "ds";
    instructions::buildDataset(c);
    const fs::path d = folder / "data";
    fs::create_directories(d);
    std::vector<std::string> seen = linesOf(folder / "ds/train.jsonl");
    REQUIRE(seen.size() >= 8);
    for (std::size_t i = 1; i < seen.size(); i += 2) {
      json e = json::parse(seen[i]);
      e["max_steps"] = 4;
      seen[i] = e.dump();
    }
    writeLines((d / "val_seen.jsonl").string(), seen);
    fs::copy_file(folder / "ds/val_seen.jsonl", d / "val_unseen.jsonl");
    fs::copy(folder / "ds/worlds", d / "worlds");
    return d.string();
  }();
  return dir;
}

// The oracle's evaluation of the first `limit` episodes of a split into `out`.
void oracleEval(const std::string& split, std::optional<long long> limit, const std::string& out,
                sim::MetricConvention convention = sim::MetricConvention::Textbook) {
  EvalConfig c;
  c.data = data() + "/" + split + ".jsonl";
  c.policy = "oracle";
  c.limit = limit;
  c.convention = convention;
  c.out = out;
  evaluate(c);
}

ResultsConfig tableConfig(const std::string& out) {
  ResultsConfig rc;
  rc.data = data();
  rc.rows = {"oracle"};
  rc.limit = 6;
  rc.out = out;
  return rc;
}

json jsonOf(const std::string& file) {
  return json::parse(slurp(file));
}

// The rows of tableN.json on `split`, by row key, in the file's order.
std::vector<json> rowsOn(const json& doc, const std::string& split) {
  std::vector<json> out;
  for (const json& r : doc["rows"])
    if (r["split"] == split) out.push_back(r);
  return out;
}

}  // namespace

TEST_CASE("an external row of an fsdvln eval folder has exactly that evaluation's numbers",
          "[eval][table]") {
  TempDir dir("results-ext");
  const std::string seen = dir / "py_seen", unseen = dir / "py_unseen";
  oracleEval("val_seen", 6, seen);
  oracleEval("val_unseen", std::nullopt, unseen);
  const json summary = jsonOf(seen + "/summary.json");
  // Not all successes: the interval and the means are not the trivial ones.
  REQUIRE(summary["metrics"]["success_rate"].get<double>() > 0);
  REQUIRE(summary["metrics"]["success_rate"].get<double>() < 1);
  // Only episodes.jsonl matters: a folder without summary.json is a row of policy "external".
  const std::string bare = dir / "bare";
  fs::create_directories(bare);
  fs::copy_file(seen + "/episodes.jsonl", bare + "/episodes.jsonl");

  ResultsConfig rc = tableConfig(dir / "t1");
  rc.external = {{"py", seen}, {"bare", bare}, {"py", unseen}};
  const ResultsReport r = resultsTable(1, rc);

  const json doc = jsonOf(dir / "t1/table1.json");
  const std::vector<json> onSeen = rowsOn(doc, "val_seen");
  REQUIRE(onSeen.size() == 3);  // the table's rows, then the external ones in the order given
  CHECK(onSeen[0]["row"] == "oracle");
  CHECK(onSeen[1]["row"] == "py");
  CHECK(onSeen[2]["row"] == "bare");
  const json& py = onSeen[1];
  CHECK(py["metrics"] == summary["metrics"]);
  CHECK(py["success_rate_ci95"] == summary["success_rate_ci95"]);
  CHECK(py["episodes"] == summary["episodes"]);
  CHECK(py["policy"] == "oracle");
  CHECK(py["mode"] == "external");
  CHECK(py["model"] == "");
  CHECK(py["model_sha256"].is_null());
  CHECK(py["eval_dir"] == seen);
  CHECK(py["episodes_sha256"] == sha256File(seen + "/episodes.jsonl"));
  // The same episodes flown by the table's own oracle row: the same numbers.
  CHECK(onSeen[0]["metrics"] == summary["metrics"]);
  CHECK(onSeen[2]["policy"] == "external");
  CHECK(onSeen[2]["metrics"] == summary["metrics"]);
  // On val_unseen only py has a folder; bare is a row of dashes there and absent from the files.
  const std::vector<json> onUnseen = rowsOn(doc, "val_unseen");
  REQUIRE(onUnseen.size() == 2);
  CHECK(onUnseen[1]["row"] == "py");
  CHECK(onUnseen[1]["metrics"] == jsonOf(unseen + "/summary.json")["metrics"]);

  const std::string csv = slurp(dir / "t1/table1.csv");
  CHECK_THAT(csv, Catch::Contains("\nval_seen,py,oracle,external,,6,"));
  CHECK_THAT(csv, Catch::Contains("\nval_seen,bare,external,external,,6,"));
  CHECK_THAT(csv, Catch::Contains("\nval_unseen,py,oracle,external,,2,"));
  CHECK_THAT(csv, !Catch::Contains("val_unseen,bare"));
  CHECK_THAT(r.markdown,
             Catch::Contains("| py (external) | " +
                             fsd::fixed(100 * summary["metrics"]["success_rate"].get<double>(), 1) +
                             " ["));
  const std::string noFolder = "| bare (external) | — | — | — | — | — | — | — |";
  CHECK_THAT(r.markdown, Catch::Contains(noFolder));
  // The header: each folder's episodes.jsonl with its SHA-256, and the policy its summary names.
  CHECK_THAT(r.markdown,
             Catch::Contains("- py (external): external, no model; val_seen: " + seen +
                             "/episodes.jsonl (sha256 " + sha256File(seen + "/episodes.jsonl") +
                             ", policy oracle); val_unseen: " + unseen));
  CHECK_THAT(r.markdown, Catch::Contains("- bare (external): external, no model; val_seen: " +
                                         bare + "/episodes.jsonl (sha256 "));
  CHECK_THAT(r.summary, Catch::Contains("py (external) SR 100.0 %"));
  // Read, never copied: the table folder holds its own evaluations alone.
  for (const auto& [file, bytes] : folderFiles(dir / "t1")) {
    INFO(file);
    CHECK((file.rfind("table1.", 0) == 0 || file.rfind("runs/val_seen/oracle/", 0) == 0 ||
           file.rfind("runs/val_unseen/oracle/", 0) == 0));
  }
  // The same command again: the same bytes.
  rc.out = dir / "t1b";
  resultsTable(1, rc);
  CHECK(slurp(dir / "t1b/table1.json") == slurp(dir / "t1/table1.json"));
  CHECK(slurp(dir / "t1b/table1.md") == slurp(dir / "t1/table1.md"));
}

TEST_CASE("an external row's summary.json gives its policy's name, nothing else", "[eval][table]") {
  TempDir dir("results-ext-policy");
  const std::string py = dir / "py";
  fs::create_directories(py);
  oracleEval("val_unseen", std::nullopt, dir / "ev");
  fs::copy_file(dir / "ev/episodes.jsonl", py + "/episodes.jsonl");
  // A Python evaluator's summary: only `policy` is read, the rest is its own.
  std::ofstream(py + "/summary.json") << R"({"policy": "my_torch_policy", "anything": [1, 2]})";
  ResultsConfig rc = tableConfig(dir / "t1");
  rc.splits = {"val_unseen"};
  rc.external = {{"py", py}};
  resultsTable(1, rc);
  CHECK_THAT(slurp(dir / "t1/table1.csv"), Catch::Contains("\nval_unseen,py,my_torch_policy,"));
  CHECK_THAT(slurp(dir / "t1/table1.md"), Catch::Contains(", policy my_torch_policy)"));
}

TEST_CASE("an external folder that does not fit is one line before anything flies",
          "[eval][table]") {
  TempDir dir("results-ext-bad");
  const std::string ev = dir / "ev";
  oracleEval("val_seen", 6, ev);
  const std::vector<std::string> lines = linesOf(ev + "/episodes.jsonl");
  REQUIRE(lines.size() == 6);
  const std::string file = data() + "/val_seen.jsonl";
  const std::string id2 = json::parse(lines[2])["episode_id"];
  // A folder of these lines; the table into dir/out must fail with `message`, writing nothing.
  int n = 0;
  auto check = [&](const std::vector<std::string>& text, ResultsConfig rc,
                   const std::string& message) {
    const std::string folder = dir / ("case" + std::to_string(n++));
    fs::create_directories(folder);
    writeLines(folder + "/episodes.jsonl", text);
    for (ExternalEval& e : rc.external)
      if (e.dir.empty()) e.dir = folder;
    const std::string err = errorOf([&] { resultsTable(1, rc); });
    INFO(folder);
    CHECK_THAT(err, Catch::Contains(message));
    CHECK(err.find('\n') == std::string::npos);
    CHECK_FALSE(fs::exists(rc.out));
    for (const auto& e : fs::directory_iterator(dir.path()))
      CHECK(e.path().filename().string().rfind(".out", 0) != 0);  // no staging folder left
  };
  auto with = [&](std::optional<long long> limit) {
    ResultsConfig rc = tableConfig(dir / "out");
    rc.limit = limit;
    rc.external = {{"py", ""}};
    return rc;
  };
  auto edited = [&](std::size_t k, const std::function<void(json&)>& f) {
    std::vector<std::string> out = lines;
    json l = json::parse(out[k]);
    f(l);
    out[k] = l.dump();
    return out;
  };
  // Which episodes: the count, an id, a world, the order.
  check(lines, with(5),
        "/episodes.jsonl: 6 episodes, but the table compares the first 5 of val_seen (use "
        "--limit 6)");
  check(lines, with(std::nullopt),
        ": 6 episodes, but the table compares all " + std::to_string(linesOf(file).size()) +
            " of val_seen (use --limit 6)");
  check(edited(2, [](json& l) { l["episode_id"] = "x"; }), with(6),
        "/episodes.jsonl:3: /episode_id: expected \"" + id2 + "\" (index 2 of " + file +
            ", the split it follows longest), got \"x\"");
  check(edited(0, [](json& l) { l["episode_id"] = "y"; }), with(6),
        "/episodes.jsonl:1: /episode_id: expected \"" +
            json::parse(lines[0])["episode_id"].get<std::string>() + "\" (index 0 of " + file +
            "; no split of the table starts with this episode), got \"y\"");
  check(edited(3, [](json& l) { l["world"] = "worlds/other.json"; }), with(6),
        "/episodes.jsonl:4: /world: expected \"worlds/demo.json\" (index 3 of " + file);
  check(edited(1, [](json& l) { l["index"] = 4; }), with(6),
        "/episodes.jsonl:2: /index: expected 1 (one line per episode, in index order from 0), "
        "got 4");
  // The convention, and lines that are not what fsdvln eval writes.
  check(edited(0, [](json& l) { l["metrics"]["convention"] = "aerialvln"; }), with(6),
        "/episodes.jsonl:1: /metrics/convention: expected \"textbook\" (the table's --metrics), "
        "got \"aerialvln\"");
  check(edited(4, [](json& l) { l["metrics"]["success"] = "yes"; }), with(6),
        "/episodes.jsonl:5: /metrics/success: expected true or false, got \"yes\"");
  check(edited(5, [](json& l) { l.erase("steps"); }), with(6), "/episodes.jsonl:6: /steps: ");
  check(edited(5, [](json& l) { l["reason"] = "crashed"; }), with(6),
        "/episodes.jsonl:6: /reason: expected stop, collision, step_limit, out_of_bounds or null");
  std::vector<std::string> broken = lines;
  broken[1] = broken[1].substr(0, 20);
  check(broken, with(6), "/episodes.jsonl:2:");
  check({}, with(6), "/episodes.jsonl: expected one line per episode, got an empty file");

  // Row names: a row of the table, two characters out, one row twice on a split, --rows.
  ResultsConfig rc = with(6);
  rc.external = {{"fsd", ""}};
  check(lines, rc, "'fsd' is a row of Table 1: give the external row another name");
  rc.external = {{"py.2", ""}};
  check(lines, rc, "row name 'py.2': expected letters, digits, '_' and '-'");
  rc.external = {{"py", ev}, {"py", ""}};
  check(lines, rc, "row py: two folders for val_seen (" + ev + " and ");
  rc.external = {{"py", ""}};
  rc.rows = {"oracle", "py"};
  check(lines, rc, "rows: unknown row 'py' of Table 1 (valid: ");
  check(lines, rc, "an --eval row is always included");

  // Table 4's rows are taken too.
  rc = with(6);
  rc.rows = {"h1"};
  rc.model = {{"h1", ev + "/summary.json"}};  // never loaded: the check comes first
  rc.external = {{"h2", ev}};
  CHECK_THAT(errorOf([&] { resultsTable(4, rc); }),
             Catch::Contains("--eval h2=" + ev + ": 'h2' is a row of Table 4"));
  CHECK_FALSE(fs::exists(rc.out));

  // No episodes.jsonl.
  rc = with(6);
  rc.external = {{"py", dir / "nothing"}};
  check(lines, rc, "row py: " + (dir / "nothing") + "/episodes.jsonl does not exist");

  // A split that runs out, and two splits that hold the same episodes.
  TempDir other("results-ext-bad-data");
  fs::copy(data() + "/worlds", other / "worlds");
  std::vector<std::string> four = linesOf(file);
  four.resize(4);
  writeLines(other / "val_seen.jsonl", four);
  writeLines(other / "val_unseen.jsonl", linesOf(data() + "/val_unseen.jsonl"));
  rc = with(std::nullopt);
  rc.data = other.str();
  check(lines, rc,
        ": 6 episodes, but the table compares all 4 of val_seen (" + (other / "val_seen.jsonl") +
            " holds no more)");
  writeLines(other / "val_unseen.jsonl", four);
  rc.limit = 4;
  std::vector<std::string> first4 = lines;
  first4.resize(4);
  check(first4, rc,
        ": its 4 episodes are those of val_seen and of val_unseen: the table cannot tell which "
        "split it holds");
}
