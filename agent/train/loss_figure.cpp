#include "agent/train/loss_figure.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>

#include "core/chart.h"
#include "core/error.h"
#include "core/files.h"
#include "core/json_reader.h"
#include "core/text.h"

namespace fsd::agent::train {

namespace {

constexpr std::size_t kFields = 6;
constexpr const char* kFieldNames[kFields] = {"stage", "step",      "loss",
                                              "lr",    "grad_norm", "samples_per_s"};

// A value as a message shows it: quoted, so that an empty field or a space can be seen.
std::string got(std::string_view text) {
  constexpr std::size_t kMax = 40;
  if (text.size() > kMax) return "'" + std::string(text.substr(0, kMax)) + "...'";
  return "'" + std::string(text) + "'";
}

[[noreturn]] void fail(const std::string& label, int line, const std::string& what) {
  throw Error(label + ":" + std::to_string(line) + ": " + what);
}

// from_chars, not strtod: it takes no leading space or '+', no hex, and no locale.
double number(const std::string& label, int line, std::size_t field, std::string_view text) {
  double v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(v) || v < 0)
    fail(label, line,
         std::string(kFieldNames[field]) + ": expected a finite number >= 0, got " + got(text));
  return v;
}

long long integer(std::string_view text) {
  long long v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  return ec == std::errc() && end == text.data() + text.size() ? v : -1;
}

std::size_t windowFor(std::size_t n) {
  std::size_t w = static_cast<std::size_t>(std::lround(static_cast<double>(n) / 20));
  if (w % 2 == 0) ++w;
  return std::max<std::size_t>(5, w);
}

}  // namespace

std::vector<LossRow> parseLossCsv(const std::string& text, const std::string& label) {
  if (text.empty())
    fail(label, 1, std::string("expected the header ") + kLossCsvHeader + ", got an empty file");
  std::vector<LossRow> rows;
  std::size_t pos = 0;
  int line = 0, stage2_line = 0;
  while (pos < text.size()) {
    const std::size_t eol = std::min(text.find('\n', pos), text.size());
    const std::string_view row(text.data() + pos, eol - pos);
    pos = eol + 1;
    ++line;
    if (line == 1) {
      if (row != kLossCsvHeader)
        fail(label, 1, std::string("expected the header ") + kLossCsvHeader + ", got " + got(row));
      continue;
    }
    std::vector<std::string_view> f;
    for (std::size_t a = 0;;) {
      const std::size_t b = std::min(row.find(',', a), row.size());
      f.push_back(row.substr(a, b - a));
      if (b == row.size()) break;
      a = b + 1;
    }
    if (f.size() != kFields)
      fail(label, line,
           "expected 6 fields (" + std::string(kLossCsvHeader) + "), got " +
               std::to_string(row.empty() ? 0 : f.size()) +
               (row.empty() ? " (an empty line)" : ""));
    LossRow r;
    r.line = line;
    if (f[0] != "1" && f[0] != "2") fail(label, line, "stage: expected 1 or 2, got " + got(f[0]));
    r.stage = f[0] == "1" ? 1 : 2;
    if (r.stage == 2 && stage2_line == 0) stage2_line = line;
    if (r.stage == 1 && stage2_line != 0)
      fail(label, line,
           "stage: expected 2 (stage 2 began at line " + std::to_string(stage2_line) + "), got 1");
    r.step = integer(f[1]);
    const long long after = rows.empty() ? 0 : rows.back().step;
    if (r.step <= after)
      fail(
          label, line,
          "step: expected an integer > " + std::to_string(after) +
              (rows.empty() ? "" : " (the step of line " + std::to_string(rows.back().line) + ")") +
              ", got " + got(f[1]));
    r.loss = number(label, line, 2, f[2]);
    r.lr = number(label, line, 3, f[3]);
    r.grad_norm = number(label, line, 4, f[4]);
    r.samples_per_s = number(label, line, 5, f[5]);
    rows.push_back(r);
  }
  if (rows.empty()) throw Error(label + ": expected at least one row after the header, got none");
  return rows;
}

std::vector<LossRow> readLossCsv(const std::string& path) {
  return parseLossCsv(readTextFile(path), path);
}

LossSummary summarizeLoss(const std::vector<LossRow>& rows) {
  LossSummary s;
  const std::size_t n = s.rows = rows.size();
  s.window = windowFor(n);
  s.trend.assign(n, 0);
  if (n == 0) return s;
  const std::size_t half = s.window / 2;
  std::vector<double> relative;
  // Prefix sums per stage segment: the window never reaches across a stage boundary.
  for (std::size_t begin = 0; begin < n;) {
    std::size_t end = begin;
    while (end < n && rows[end].stage == rows[begin].stage) ++end;
    std::vector<double> sum(end - begin + 1, 0);
    for (std::size_t i = begin; i < end; ++i) sum[i - begin + 1] = sum[i - begin] + rows[i].loss;
    for (std::size_t i = begin; i < end; ++i) {
      const std::size_t lo = i - std::min(half, i - begin), hi = std::min(end, i + half + 1);
      s.trend[i] = (sum[hi - begin] - sum[lo - begin]) / static_cast<double>(hi - lo);
      if (hi - lo == s.window && s.trend[i] > 0)
        relative.push_back(std::abs(rows[i].loss - s.trend[i]) / s.trend[i]);
    }
    begin = end;
  }
  const std::size_t last = std::max<std::size_t>(1, (n + 9) / 10);
  double tail = 0;
  for (std::size_t i = n - last; i < n; ++i) tail += s.trend[i];
  s.final_loss = tail / static_cast<double>(last);
  if (!relative.empty()) {
    std::sort(relative.begin(), relative.end());
    const std::size_t m = relative.size() / 2;
    s.oscillation = relative.size() % 2 ? relative[m] : (relative[m - 1] + relative[m]) / 2;
  }
  return s;
}

const char* toString(StageFilter s) {
  switch (s) {
    case StageFilter::Stage1: return "1";
    case StageFilter::Stage2: return "2";
    case StageFilter::All: break;
  }
  return "all";
}

std::optional<StageFilter> parseStageFilter(const std::string& word) {
  for (StageFilter s : {StageFilter::All, StageFilter::Stage1, StageFilter::Stage2})
    if (word == toString(s)) return s;
  return std::nullopt;
}

LossRun loadLossRun(const std::string& dir, StageFilter filter) {
  namespace fs = std::filesystem;
  LossRun run;
  run.dir = dir;
  const fs::path p(dir);
  // "runs/mse/" and "." name a folder too.
  fs::path whole = fs::absolute(p).lexically_normal();
  if (!whole.has_filename()) whole = whole.parent_path();
  run.name = whole.filename().string();
  const std::string csv = (p / "loss.csv").string();
  std::error_code ec;
  if (!fs::exists(csv, ec))
    throw Error(csv + ": cannot open: no loss.csv in the run folder (the trainer writes it)");
  run.rows = readLossCsv(csv);
  if (filter != StageFilter::All) {
    const int keep = filter == StageFilter::Stage1 ? 1 : 2;
    run.rows.erase(std::remove_if(run.rows.begin(), run.rows.end(),
                                  [keep](const LossRow& r) { return r.stage != keep; }),
                   run.rows.end());
    if (run.rows.empty())
      throw Error(csv + ": expected rows of stage " + std::to_string(keep) +
                  " (--stage), got none");
  }
  const std::string config = (p / "train_config.json").string();
  if (fs::exists(config, ec)) {
    const json::Json j = json::parse(readTextFile(config), config);
    json::ObjectReader r(config, j, "");
    if (const auto loss = r.optionalString("loss")) {
      if (*loss != "mse" && *loss != "tw_mse") r.failAt("loss", "\"mse\" or \"tw_mse\"");
      run.loss_kind = *loss;
    }
    // A baseline's run minimises a cross-entropy, whatever its (fsd) loss field says.
    if (j.is_object() && j.contains("baseline")) run.loss_kind = "cross_entropy";
    // The rest of the file is the trainer's: not read here, so not warned about either.
  }
  return run;
}

std::vector<LossSummary> writeLossFigure(const std::vector<LossRun>& runs,
                                         const LossFigureConfig& config, const std::string& path) {
  if (runs.empty()) throw Error(path + ": no runs to draw");
  std::vector<LossSummary> summaries;
  double lo = INFINITY, hi = -INFINITY;
  for (const LossRun& run : runs) {
    summaries.push_back(summarizeLoss(run.rows));
    for (const LossRow& r : run.rows) {
      if (config.log_y && !(r.loss > 0))
        throw Error(run.dir + "/loss.csv:" + std::to_string(r.line) +
                    ": loss: expected a number > 0 for a log axis (--log), got " +
                    format("%g", r.loss));
      lo = std::min(lo, r.loss);
      hi = std::max(hi, r.loss);
    }
  }
  // One y range for every panel, so that the curves compare at a glance; 5 % spare each side.
  chart::Axis y;
  y.log = config.log_y;
  y.label = config.log_y ? "loss (log)" : "loss";
  if (config.log_y) {
    const double a = std::log10(lo), b = std::log10(hi), pad = std::max(0.05 * (b - a), 0.02);
    y.lo = std::pow(10.0, a - pad);
    y.hi = std::pow(10.0, b + pad);
  } else {
    const double pad = hi > lo ? 0.05 * (hi - lo) : std::max(0.1 * std::abs(hi), 1e-3);
    y.lo = std::max(0.0, lo - pad);
    y.hi = hi + pad;
  }
  std::vector<chart::Panel> panels;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const LossRun& run = runs[k];
    chart::Panel p;
    std::string name = run.name.size() > 40 ? run.name.substr(0, 37) + "..." : run.name;
    p.title = "(" + std::string(1, static_cast<char>('a' + k % 26)) + ") " + name;
    if (!run.loss_kind.empty())
      p.title += run.loss_kind == "mse"             ? ", MSE"
                 : run.loss_kind == "cross_entropy" ? ", cross-entropy"
                                                    : ", TW-MSE";
    p.y = y;
    const double first = static_cast<double>(run.rows.front().step);
    const double last = static_cast<double>(run.rows.back().step);
    p.x.lo = first > 1 ? first : 0;
    p.x.hi = last > p.x.lo ? last : p.x.lo + 1;
    p.x.label = "optimiser step";
    // The raw curve is one line (its jump at a stage boundary is data); the trend is one per
    // stage, as it is computed.
    chart::Line raw{{}, {}, {174, 199, 232}, 1};
    std::vector<chart::Line> trends;
    for (std::size_t i = 0; i < run.rows.size(); ++i) {
      const double x = static_cast<double>(run.rows[i].step);
      raw.x.push_back(x);
      raw.y.push_back(run.rows[i].loss);
      if (i == 0 || run.rows[i].stage != run.rows[i - 1].stage) {
        if (i > 0)
          p.marks.push_back({(static_cast<double>(run.rows[i - 1].step) + x) / 2, "stage 2"});
        trends.push_back({{}, {}, {31, 119, 180}, 2});
      }
      trends.back().x.push_back(x);
      trends.back().y.push_back(summaries[k].trend[i]);
    }
    p.lines.push_back(std::move(raw));
    for (chart::Line& t : trends) p.lines.push_back(std::move(t));
    panels.push_back(std::move(p));
  }
  chart::writePanelsPng(panels, chart::Layout{kLossPanelWidth, kLossPanelHeight}, path);
  return summaries;
}

std::string lossSummaryLine(const LossRun& run, const LossSummary& s) {
  return run.dir + ": " + std::to_string(s.rows) + " rows, final loss " +
         format("%.6g", s.final_loss) + ", oscillation " +
         (s.oscillation ? format("%.4f", *s.oscillation) : std::string("n/a"));
}

}  // namespace fsd::agent::train
