#include "agent/eval/results_tables.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <set>
#include <sstream>

#include "agent/eval/detail/eval_files.h"
#include "agent/eval/evaluation.h"
#include "core/error.h"
#include "core/files.h"
#include "core/json_reader.h"
#include "core/sha256.h"
#include "core/staging.h"
#include "core/table.h"
#include "core/text.h"
#include "sim/episode.h"
#include "sim/metrics_json.h"
#include "sim/step_record.h"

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

// What a table prints of one row on one split: `summary` holds `episodes`, `metrics` and
// `success_rate_ci95` as an evaluation's summary.json states them.
struct Cell {
  Json summary;
  double sr = 0, low = 0, high = 0;
};

Cell cellFrom(Json summary) {
  Cell c;
  c.summary = std::move(summary);
  c.sr = c.summary["metrics"]["success_rate"].get<double>();
  c.low = c.summary["success_rate_ci95"]["low"].get<double>();
  c.high = c.summary["success_rate_ci95"]["high"].get<double>();
  return c;
}

std::string pct(double x) {
  return fixed(100 * x, 1);
}
// A mean that a convention may leave out (SPL, nDTW: null in the file): "n/a" for people.
std::string orNone(const Json& value, int decimals, const char* none) {
  return value.is_null() ? std::string(none) : fixed(value.get<double>(), decimals);
}

// ------------------------------------------------------------------ external rows (--eval)

// One --eval folder, read and checked: which split it holds and what its lines aggregate to.
struct External {
  std::string row, dir;
  std::string file;    // DIR/episodes.jsonl
  std::string sha256;  // of its bytes
  std::string policy;  // summary.json's, or "external"
  std::string split;
  Cell cell;
};

// An episode as an episodes.jsonl line and a split file both name it.
struct EpisodeName {
  std::string id, world;
  bool operator==(const EpisodeName& o) const { return id == o.id && world == o.world; }
};

// The cell of an external row: the figures evaluate() writes into summary.json, by the same
// function (detail::countOf), so that a folder `fsdvln eval` made gives exactly its own
// summary's numbers (tested).
Cell externalCell(const std::vector<detail::Result>& results, sim::MetricConvention convention) {
  std::vector<const detail::Result*> all;
  for (const detail::Result& r : results) all.push_back(&r);
  const detail::Counted counted = detail::countOf(convention, all);
  Json summary;
  summary["episodes"] = counted.report.episodes;
  summary["metrics"] = sim::aggregateToJson(counted.report.aggregate);
  summary["success_rate_ci95"] = detail::successIntervalJson(counted);
  return cellFrom(std::move(summary));
}

// DIR/episodes.jsonl's lines, each as `fsdvln eval` writes it (index in order from 0,
// episode_id, world, metrics in the table's convention, steps, reason); an error names FILE:LINE
// and the pointer.
void readLines(External& e, std::vector<EpisodeName>& names, std::vector<detail::Result>& results,
               sim::MetricConvention convention) {
  const std::string text = readTextFile(e.file);
  e.sha256 = sha256Hex(text);
  std::istringstream in(text);
  int number = 0;
  for (std::string content; std::getline(in, content);) {
    ++number;
    const std::string source = e.file + ":" + std::to_string(number);
    Json line = detail::parseJsonLine(content, e.file, number);
    json::ObjectReader r(source, line, "");
    const long long want = number - 1;
    if (r.integer("index", 0, 1000000000000LL) != want)
      r.failAt("index", std::to_string(want) + " (one line per episode, in index order from 0)");
    EpisodeName name{r.string("episode_id"), r.string("world")};
    r.integer("steps", 0, 100000000);
    detail::Result result = detail::resultFrom(source, std::move(line), Json(), "");
    if (result.metrics.convention != convention)
      json::failValue(source, "/metrics/convention",
                      "\"" + std::string(sim::toString(convention)) + "\" (the table's --metrics)",
                      result.line["metrics"]["convention"]);
    names.push_back(std::move(name));
    results.push_back(std::move(result));
  }
  if (number == 0) throw Error(e.file + ": expected one line per episode, got an empty file");
}

std::string policyOf(const std::string& dir) {
  const std::string file = (fs::path(dir) / "summary.json").string();
  if (!fs::is_regular_file(file)) return "external";
  const Json doc = json::parse(readTextFile(file), file);
  // Only the name is read: the rest is the evaluator's own (no warnings for it).
  const std::string policy =
      json::ObjectReader(file, doc, "").optionalString("policy").value_or("");
  return policy.empty() ? "external" : policy;
}

// The split whose first N episodes (N: --limit or all) the folder's lines are, or an error
// naming the first difference from the split it follows longest (the first of those on a tie).
std::string splitOf(const External& e, const std::vector<EpisodeName>& names,
                    const ResultsConfig& config, const std::map<std::string, std::string>& files,
                    const std::map<std::string, std::vector<EpisodeName>>& episodes) {
  std::vector<std::string> fits;
  std::string best;
  std::size_t bestAgree = 0;
  for (const std::string& split : config.splits) {
    const std::vector<EpisodeName>& all = episodes.at(split);
    const std::size_t compared =
        config.limit ? std::min(all.size(), static_cast<std::size_t>(*config.limit)) : all.size();
    const std::size_t common = std::min(names.size(), all.size());
    std::size_t agree = 0;
    while (agree < common && names[agree] == all[agree]) ++agree;
    if (agree == names.size() && agree == compared) fits.push_back(split);
    if (best.empty() || agree > bestAgree) best = split, bestAgree = agree;
  }
  if (fits.size() > 1)
    throw Error(e.file + ": its " + std::to_string(names.size()) + " episodes are those of " +
                fits[0] + " and of " + fits[1] + ": the table cannot tell which split it holds");
  if (fits.size() == 1) return fits[0];

  const std::vector<EpisodeName>& all = episodes.at(best);
  const std::size_t compared =
      config.limit ? std::min(all.size(), static_cast<std::size_t>(*config.limit)) : all.size();
  const std::size_t k = bestAgree;
  if (k < compared && k < names.size()) {
    // A line within the compared episodes names another episode.
    const bool id = names[k].id != all[k].id;
    std::string which;  // which split the message speaks of, when the table has several
    if (config.splits.size() > 1)
      which = k > 0 ? ", the split it follows longest"
                    : "; no split of the table starts with this episode";
    const std::string where =
        " (index " + std::to_string(k) + " of " + files.at(best) + which + ")";
    json::failValue(e.file + ":" + std::to_string(k + 1), id ? "/episode_id" : "/world",
                    Json(id ? all[k].id : all[k].world).dump() + where,
                    Json(id ? names[k].id : names[k].world));
  }
  const std::string wanted = config.limit && compared < all.size()
                                 ? "the first " + std::to_string(compared) + " of " + best
                                 : "all " + std::to_string(compared) + " of " + best;
  std::string hint;
  if (k == names.size())
    hint = " (use --limit " + std::to_string(names.size()) + ")";
  else if (k == all.size())
    hint = " (" + files.at(best) + " holds no more)";
  throw Error(e.file + ": " + std::to_string(names.size()) + " episodes, but the table compares " +
              wanted + hint);
}

bool validRowName(const std::string& name) {
  return !name.empty() && std::all_of(name.begin(), name.end(), [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-';
  });
}

// Every --eval folder, read and checked against the splits before anything flies.
std::vector<External> readExternal(int table, const std::vector<ResultsRow>& all,
                                   const ResultsConfig& config,
                                   const std::map<std::string, std::string>& splitFile) {
  std::vector<External> out;
  if (config.external.empty()) return out;
  for (const ExternalEval& x : config.external) {
    const std::string flag = "--eval " + x.row + "=" + x.dir + ": ";
    if (!validRowName(x.row))
      throw Error(flag + "row name '" + x.row + "': expected letters, digits, '_' and '-'");
    if (std::any_of(all.begin(), all.end(), [&](const ResultsRow& r) { return r.key == x.row; }))
      throw Error(flag + "'" + x.row + "' is a row of Table " + std::to_string(table) +
                  ": give the external row another name");
  }
  std::map<std::string, std::vector<EpisodeName>> episodes;  // split -> its file's episodes
  for (const std::string& split : config.splits) {
    std::vector<EpisodeName>& names = episodes[split];  // an empty split file fits nothing
    for (const sim::Episode& ep : sim::loadEpisodes(splitFile.at(split)))
      names.push_back({ep.episode_id, ep.world});
  }
  for (const ExternalEval& x : config.external) {
    External e;
    e.row = x.row;
    e.dir = x.dir;
    e.file = (fs::path(x.dir) / "episodes.jsonl").string();
    if (!fs::is_regular_file(e.file))
      throw Error("row " + x.row + ": " + e.file +
                  " does not exist (--eval ROW=DIR names an evaluation folder)");
    std::vector<EpisodeName> names;
    std::vector<detail::Result> results;
    readLines(e, names, results, config.convention);
    e.split = splitOf(e, names, config, splitFile, episodes);
    for (const External& o : out)
      if (o.row == e.row && o.split == e.split)
        throw Error("row " + e.row + ": two folders for " + e.split + " (" + o.dir + " and " +
                    e.dir + ")");
    e.policy = policyOf(x.dir);
    e.cell = externalCell(results, config.convention);
    out.push_back(std::move(e));
  }
  return out;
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
                  " (valid: " + valid +
                  (std::any_of(config.external.begin(), config.external.end(),
                               [&](const ExternalEval& x) { return x.row == want; })
                       ? "; an --eval row is always included"
                       : "") +
                  ")");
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
  const std::vector<External> external = readExternal(table, all, config, splitFile);
  std::vector<std::string> externalRows;  // in the order first given
  for (const External& e : external)
    if (std::find(externalRows.begin(), externalRows.end(), e.row) == externalRows.end())
      externalRows.push_back(e.row);

  StagingFolder folder(config.out, tableKind(table, config.splits, rows), config.force);
  const fs::path staging(folder.staging());
  std::map<std::string, std::map<std::string, Cell>> cells;  // split -> row -> cell
  std::map<std::string, long long> splitSize;
  if (progress)
    for (const External& e : external)
      progress(e.split + ", " + e.row +
               " (external): " + std::to_string(e.cell.summary["episodes"].get<long long>()) +
               " episodes read from " + e.file);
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
      Cell c =
          cellFrom(json::parse(readTextFile(ec.out + "/summary.json"), ec.out + "/summary.json"));
      splitSize[split] = c.summary["episodes"].get<long long>();
      cells[split][r.key] = std::move(c);
    }
  }
  // The external rows' cells, keyed apart so that no external row is taken for a built-in one.
  std::map<std::string, std::map<std::string, const External*>> externalOf;  // split -> row
  for (const External& e : external) externalOf[e.split][e.row] = &e;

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
  for (const std::string& row : externalRows) {
    // Read, not flown: each split's folder, the bytes it was read from and whose policy it is.
    md += "  - " + row + " (external): external, no model";
    for (const External& e : external)
      if (e.row == row)
        md +=
            "; " + e.split + ": " + e.file + " (sha256 " + e.sha256 + ", policy " + e.policy + ")";
    md += "\n";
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
    // One line of each file per row with a cell on this split.
    auto add = [&](const std::string& key, const std::string& label, const std::string& policy,
                   const std::string& mode, const std::string& model, const Cell& c,
                   const External* e) {
      const Json& m = c.summary["metrics"];
      const std::string episodes = std::to_string(c.summary["episodes"].get<long long>());
      t.addRow({label, pct(c.sr) + " [" + pct(c.low) + ", " + pct(c.high) + "]",
                pct(m["oracle_success_rate"].get<double>()), orNone(m["spl"], 3, "n/a"),
                fixed(m["ne_m"].get<double>(), 1), orNone(m["ndtw"], 3, "n/a"),
                pct(m["collision_rate"].get<double>()), episodes});
      csv.addRow({split, key, policy, mode, model, episodes, fixed(c.sr, 6), fixed(c.low, 6),
                  fixed(c.high, 6), fixed(m["oracle_success_rate"].get<double>(), 6),
                  orNone(m["spl"], 6, ""), fixed(m["ne_m"].get<double>(), 6),
                  orNone(m["ndtw"], 6, ""), fixed(m["collision_rate"].get<double>(), 6)});
      Json jr;
      jr["split"] = split;
      jr["row"] = key;
      jr["policy"] = policy;
      jr["mode"] = mode;
      jr["model"] = model;
      jr["model_sha256"] = model.empty() ? Json(nullptr) : Json(sha256File(model));
      jr["episodes"] = c.summary["episodes"];
      jr["metrics"] = m;
      jr["success_rate_ci95"] = c.summary["success_rate_ci95"];
      if (e) {
        jr["eval_dir"] = e->dir;
        jr["episodes_sha256"] = e->sha256;
      }
      jrows.push_back(jr);
    };
    for (const ResultsRow& r : rows)
      add(r.key, r.label, r.policy, r.mode, modelOf.at(r.key), cells.at(split).at(r.key), nullptr);
    for (const std::string& row : externalRows) {
      const auto& here = externalOf[split];
      const auto it = here.find(row);
      if (it == here.end()) {  // no folder for this split
        const std::string dash = "—";
        t.addRow({row + " (external)", dash, dash, dash, dash, dash, dash, dash});
      } else {
        add(row, row + " (external)", it->second->policy, "external", "", it->second->cell,
            it->second);
      }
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
    for (const std::string& row : externalRows)
      if (externalOf[split].count(row))
        summary += ", " + row + " (external) SR " + pct(externalOf[split].at(row)->cell.sr) + " %";
  }
  const std::string n = std::to_string(table);
  writeFileAtomic((staging / ("table" + n + ".md")).string(), md);
  writeFileAtomic((staging / ("table" + n + ".csv")).string(), csv.csv());
  writeFileAtomic((staging / ("table" + n + ".json")).string(), json::dumpReadable(doc));
  folder.commit();
  return {md, summary};
}

}  // namespace fsd::agent::eval
