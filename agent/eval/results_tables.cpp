#include "agent/eval/results_tables.h"

#include <algorithm>
#include <filesystem>
#include <set>

#include "agent/eval/evaluation.h"
#include "core/error.h"
#include "core/files.h"
#include "core/json_reader.h"
#include "core/sha256.h"
#include "core/staging.h"
#include "core/table.h"
#include "core/text.h"

namespace fsd::agent::eval {

namespace fs = std::filesystem;
using json::Json;

const std::vector<ResultsRow>& table1Rows() {
  static const std::vector<ResultsRow> rows = {
      {"random", "random", "random", "random.safetensors"},
      {"seq2seq", "seq2seq (Anderson et al.)", "seq2seq", "seq2seq.safetensors"},
      {"cma", "cma (Krantz et al.)", "cma", "cma.safetensors"},
      {"reactive", "reactive (OpenFly-style)", "reactive", "reactive.safetensors"},
      {"blind", "blind (fsd, frames blanked)", "blind", "fsd-default.safetensors"},
      {"fsd", "fsd (lockstep)", "fsd", "fsd-default.safetensors"},
      {"fsd_async", "fsd (async)", "fsd", "fsd-default.safetensors", "async"},
      {"oracle", "oracle (reference)", "oracle", ""},
  };
  return rows;
}

const std::vector<ResultsRow>& table4Rows() {
  static const std::vector<ResultsRow> rows = {
      {"h1", "fsd, H = 1", "fsd", "fsd-default.safetensors"},
      {"h2", "fsd, H = 2", "fsd", "fsd-h2.safetensors"},
      {"h4", "fsd, H = 4", "fsd", "fsd-h4.safetensors"},
  };
  return rows;
}

namespace {

// The baselines a Table 1 compares fsd with (not random, not the oracle).
const std::set<std::string>& learnedBaselines() {
  static const std::set<std::string> s = {"seq2seq", "cma", "reactive", "blind"};
  return s;
}

FolderKind tableKind(int table, const std::vector<std::string>& splits,
                     const std::vector<ResultsRow>& rows) {
  const std::string n = std::to_string(table);
  FolderKind k{"a result table folder", "table" + n + ".json", "fsdvln.results_table/1", {}};
  k.contents = {"table" + n + ".md", "table" + n + ".csv"};
  for (const std::string& s : splits)
    for (const ResultsRow& r : rows)
      for (const char* f : {"summary.json", "summary.md", "episodes.jsonl", "timing.jsonl"})
        k.contents.push_back("runs/" + s + "/" + r.key + "/" + f);
  return k;
}

struct Cell {
  Json summary;
  double sr = 0, low = 0, high = 0;
};

std::string pct(double x) {
  return fixed(100 * x, 1);
}

}  // namespace

ResultsReport resultsTable(int table, const ResultsConfig& config,
                           const std::function<void(const std::string&)>& progress) {
  if (table != 1 && table != 4)
    throw Error("table: expected 1 or 4 (latency: fsdvln table latency), got " +
                std::to_string(table));
  const std::vector<ResultsRow>& all = table == 1 ? table1Rows() : table4Rows();
  std::vector<ResultsRow> rows;
  std::string valid;
  for (const ResultsRow& r : all) valid += (valid.empty() ? "" : ", ") + r.key;
  for (const std::string& want : config.rows)
    if (std::none_of(all.begin(), all.end(), [&](const ResultsRow& r) { return r.key == want; }))
      throw Error("rows: unknown row '" + want + "' of Table " + std::to_string(table) +
                  " (valid: " + valid + ")");
  for (const auto& [key, file] : config.model)
    if (std::none_of(all.begin(), all.end(), [&](const ResultsRow& r) { return r.key == key; }))
      throw Error("model: unknown row '" + key + "' of Table " + std::to_string(table) +
                  " (valid: " + valid + ")");
  for (const ResultsRow& r : all)
    if (config.rows.empty() ||
        std::find(config.rows.begin(), config.rows.end(), r.key) != config.rows.end())
      rows.push_back(r);
  if (config.splits.empty()) throw Error("splits: expected at least one split");
  if (config.limit && *config.limit < 1)
    throw Error("limit: expected at least 1 episode, got " + std::to_string(*config.limit));

  // Every input exists before any work.
  std::map<std::string, std::string> splitFile;
  for (const std::string& s : config.splits) {
    const std::string f = (fs::path(config.data) / (s + ".jsonl")).string();
    if (!fs::is_regular_file(f))
      throw Error(config.data + ": no split '" + s + "' (" + f + " does not exist)");
    splitFile[s] = f;
  }
  std::map<std::string, std::string> modelOf;
  for (const ResultsRow& r : rows) {
    const auto it = config.model.find(r.key);
    const std::string file = it != config.model.end() ? it->second
                             : r.model_file.empty()
                                 ? ""
                                 : (fs::path(config.models) / r.model_file).string();
    if (!file.empty() && !fs::is_regular_file(file))
      throw Error("row " + r.key + ": model file " + file + " does not exist" +
                  (it == config.model.end()
                       ? " (--models names the folder, --model ROW=FILE a file)"
                       : ""));
    modelOf[r.key] = file;
  }

  StagingFolder folder(config.out, tableKind(table, config.splits, rows), config.force);
  const fs::path staging(folder.staging());
  std::map<std::string, std::map<std::string, Cell>> cells;  // split -> row -> cell
  std::map<std::string, long long> splitSize;
  for (const std::string& split : config.splits) {
    for (const ResultsRow& r : rows) {
      EvalConfig ec;
      ec.data = splitFile.at(split);
      ec.policy = r.policy;
      ec.model = modelOf.at(r.key);
      ec.limit = config.limit;
      ec.seed = config.seed;
      ec.convention = config.convention;
      ec.threads = r.mode == "async" ? 1 : config.threads;
      if (r.mode == "async") {
        DualSystemConfig dc;
        dc.mode = DualMode::Async;
        dc.time_scale = config.time_scale;
        ec.dual = dc;
      }
      ec.out = (staging / "runs" / split / r.key).string();
      ec.force = true;
      fs::create_directories(fs::path(ec.out).parent_path());
      if (progress) progress(split + ", " + r.label + ": flying");
      const EvalReport rep = evaluate(ec);
      if (progress) progress(split + ", " + r.label + ": " + rep.summary);
      Cell c;
      c.summary = json::parse(readTextFile(ec.out + "/summary.json"), ec.out + "/summary.json");
      c.sr = c.summary["metrics"]["success_rate"].get<double>();
      c.low = c.summary["success_rate_ci95"]["low"].get<double>();
      c.high = c.summary["success_rate_ci95"]["high"].get<double>();
      splitSize[split] = c.summary["episodes"].get<long long>();
      cells[split][r.key] = std::move(c);
    }
  }

  const std::string title =
      table == 1 ? "Table 1: the baselines and fsd" : "Table 4: fsd's action chunk length H";
  std::string md = "# " + title + "\n\n";
  md += "- data set: " + config.data + "\n";
  for (const std::string& s : config.splits)
    md += "  - " + s + ": " + splitFile.at(s) + " (sha256 " + sha256File(splitFile.at(s)) + "), " +
          std::to_string(splitSize.at(s)) + " episodes" +
          (config.limit ? " (the first " + std::to_string(*config.limit) + ")" : "") + "\n";
  md += std::string("- convention: ") + sim::toString(config.convention) + "; seed " +
        std::to_string(config.seed) + " (episode i flies with mixSeed(seed, i))\n";
  md += "- rows (policy, mode, model):\n";
  for (const ResultsRow& r : rows) {
    const std::string& file = modelOf.at(r.key);
    md += "  - " + r.label + ": policy " + r.policy + ", " + r.mode +
          (r.mode == "async" ? " (time scale " + fixed(config.time_scale, 4) + ")" : "") + ", " +
          (file.empty() ? "no model" : file + " (sha256 " + sha256File(file) + ")") + "\n";
  }
  Table csv({{"split", Table::Align::Left},
             {"row", Table::Align::Left},
             {"policy", Table::Align::Left},
             {"mode", Table::Align::Left},
             {"model", Table::Align::Left},
             {"episodes"},
             {"sr"},
             {"sr_low"},
             {"sr_high"},
             {"osr"},
             {"spl"},
             {"ne_m"},
             {"ndtw"},
             {"collision_rate"}});
  Json doc;
  doc["schema"] = "fsdvln.results_table/1";
  doc["table"] = table;
  doc["data"] = config.data;
  doc["convention"] = sim::toString(config.convention);
  doc["seed"] = config.seed;
  Json jrows = Json::array();
  for (const std::string& split : config.splits) {
    Table t({{"method", Table::Align::Left},
             {"SR [95 % CI]"},
             {"OSR"},
             {"SPL"},
             {"NE (m)"},
             {"nDTW"},
             {"collisions"},
             {"episodes"}});
    for (const ResultsRow& r : rows) {
      const Cell& c = cells.at(split).at(r.key);
      const Json& m = c.summary["metrics"];
      t.addRow({r.label, pct(c.sr) + " [" + pct(c.low) + ", " + pct(c.high) + "]",
                pct(m["oracle_success_rate"].get<double>()), fixed(m["spl"].get<double>(), 3),
                fixed(m["ne_m"].get<double>(), 1), fixed(m["ndtw"].get<double>(), 3),
                pct(m["collision_rate"].get<double>()),
                std::to_string(c.summary["episodes"].get<long long>())});
      csv.addRow({split, r.key, r.policy, r.mode, modelOf.at(r.key),
                  std::to_string(c.summary["episodes"].get<long long>()), fixed(c.sr, 6),
                  fixed(c.low, 6), fixed(c.high, 6),
                  fixed(m["oracle_success_rate"].get<double>(), 6),
                  fixed(m["spl"].get<double>(), 6), fixed(m["ne_m"].get<double>(), 6),
                  fixed(m["ndtw"].get<double>(), 6), fixed(m["collision_rate"].get<double>(), 6)});
      Json jr;
      jr["split"] = split;
      jr["row"] = r.key;
      jr["policy"] = r.policy;
      jr["mode"] = r.mode;
      jr["model"] = modelOf.at(r.key);
      jr["model_sha256"] =
          modelOf.at(r.key).empty() ? Json(nullptr) : Json(sha256File(modelOf.at(r.key)));
      jr["episodes"] = c.summary["episodes"];
      jr["metrics"] = m;
      jr["success_rate_ci95"] = c.summary["success_rate_ci95"];
      jrows.push_back(jr);
    }
    md += "\n## " + split + " (SR, OSR and collisions in %)\n\n" + t.markdown();
  }
  doc["rows"] = jrows;

  std::string summary;
  if (table == 1) {
    // fsd against the best learned baseline, on each split it has.
    for (const std::string& split : config.splits) {
      const auto& row = cells.at(split);
      if (!row.count("fsd")) continue;
      std::string best;
      for (const auto& [key, c] : row)
        if (learnedBaselines().count(key) && (best.empty() || c.sr > row.at(best).sr)) best = key;
      if (best.empty()) continue;
      const Cell &f = row.at("fsd"), &b = row.at(best);
      const std::string line = split + ": fsd (lockstep) SR " + pct(f.sr) + " % [" + pct(f.low) +
                               ", " + pct(f.high) + "] vs the best baseline, " + best + ", " +
                               pct(b.sr) + " % [" + pct(b.low) + ", " + pct(b.high) + "]: " +
                               (b.sr > 0 ? fixed(f.sr / b.sr, 2) + "x" : std::string("baseline 0"));
      md += (summary.empty() ? "\n" : "") + std::string("- ") + line + "\n";
      summary += (summary.empty() ? "" : "; ") + line;
    }
  }
  if (summary.empty()) {
    const std::string& split = config.splits.back();
    for (const ResultsRow& r : rows)
      summary += (summary.empty() ? split + ": " : ", ") + r.key + " SR " +
                 pct(cells.at(split).at(r.key).sr) + " %";
  }
  const std::string n = std::to_string(table);
  writeFileAtomic((staging / ("table" + n + ".md")).string(), md);
  writeFileAtomic((staging / ("table" + n + ".csv")).string(), csv.csv());
  writeFileAtomic((staging / ("table" + n + ".json")).string(), json::dumpReadable(doc));
  folder.commit();
  return {md, summary};
}

}  // namespace fsd::agent::eval
