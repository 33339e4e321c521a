// loss.csv's strict reader, the oscillation measure on series whose answer is known, and the
// figure's file.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "agent/train/loss_figure.h"
#include "core/error.h"
#include "support/support.h"

namespace train = fsd::agent::train;

namespace {

const std::string kHeader = "stage,step,loss,lr,grad_norm,samples_per_s\n";

std::string errorOf(const std::string& text) {
  try {
    train::parseLossCsv(text, "run/loss.csv");
  } catch (const fsd::Error& e) {
    return e.what();
  }
  return "";
}

std::vector<train::LossRow> series(std::size_t n, double scale, double noise) {
  std::vector<train::LossRow> rows(n);
  for (std::size_t i = 0; i < n; ++i) {
    rows[i].step = static_cast<long long>(i) + 1;
    const double sign = i % 2 ? -1.0 : 1.0;
    rows[i].loss = scale * (0.05 + std::exp(-static_cast<double>(i) / 300)) * (1 + noise * sign);
  }
  return rows;
}

}  // namespace

TEST_CASE("loss.csv: a good file is read row by row", "[train][loss]") {
  const auto rows = train::parseLossCsv(kHeader +
                                            "1,1,0.912345,0.000010,3.210000,120.5\n"
                                            "1,3,0.8,0.00001,2.5,121\n"
                                            "2,4,0.5,1e-5,0,0\n",
                                        "run/loss.csv");
  REQUIRE(rows.size() == 3);
  CHECK(rows[0].stage == 1);
  CHECK(rows[0].step == 1);
  CHECK(rows[0].loss == Approx(0.912345));
  CHECK(rows[0].lr == Approx(1e-5));
  CHECK(rows[0].grad_norm == Approx(3.21));
  CHECK(rows[0].samples_per_s == Approx(120.5));
  CHECK(rows[0].line == 2);
  CHECK(rows[2].stage == 2);
  CHECK(rows[2].step == 4);
  // No newline after the last row is as good.
  CHECK(train::parseLossCsv(kHeader + "1,1,0.5,0,0,0", "x").size() == 1);
}

TEST_CASE("loss.csv: each malformed case is one line naming file, line and field",
          "[train][loss]") {
  using Catch::Matchers::Equals;
  const std::string row = "1,1,0.5,0.1,1,1\n";
  CHECK_THAT(errorOf(""), Equals("run/loss.csv:1: expected the header "
                                 "stage,step,loss,lr,grad_norm,samples_per_s, got an empty file"));
  CHECK_THAT(errorOf(kHeader),
             Equals("run/loss.csv: expected at least one row after the header, got none"));
  CHECK_THAT(errorOf("stage,step,loss,lr,grad_norm\n" + row),
             Equals("run/loss.csv:1: expected the header "
                    "stage,step,loss,lr,grad_norm,samples_per_s, got "
                    "'stage,step,loss,lr,grad_norm'"));
  CHECK_THAT(errorOf(kHeader + "1,1,0.5,0.1,1\n"),
             Equals("run/loss.csv:2: expected 6 fields "
                    "(stage,step,loss,lr,grad_norm,samples_per_s), got 5"));
  CHECK_THAT(errorOf(kHeader + row + "\n1,2,0.5,0.1,1,1\n"),
             Equals("run/loss.csv:3: expected 6 fields "
                    "(stage,step,loss,lr,grad_norm,samples_per_s), got 0 (an empty line)"));
  CHECK_THAT(errorOf(kHeader + "3,1,0.5,0.1,1,1\n"),
             Equals("run/loss.csv:2: stage: expected 1 or 2, got '3'"));
  CHECK_THAT(errorOf(kHeader + "2,1,0.5,0.1,1,1\n1,2,0.5,0.1,1,1\n"),
             Equals("run/loss.csv:3: stage: expected 2 (stage 2 began at line 2), got 1"));
  CHECK_THAT(errorOf(kHeader + "1,0,0.5,0.1,1,1\n"),
             Equals("run/loss.csv:2: step: expected an integer > 0, got '0'"));
  CHECK_THAT(errorOf(kHeader + row + "1,1,0.5,0.1,1,1\n"),
             Equals("run/loss.csv:3: step: expected an integer > 1 (the step of line 2), got '1'"));
  CHECK_THAT(errorOf(kHeader + "1,1.5,0.5,0.1,1,1\n"),
             Equals("run/loss.csv:2: step: expected an integer > 0, got '1.5'"));
  CHECK_THAT(errorOf(kHeader + "1,1,nan,0.1,1,1\n"),
             Equals("run/loss.csv:2: loss: expected a finite number >= 0, got 'nan'"));
  CHECK_THAT(errorOf(kHeader + "1,1,0.5,inf,1,1\n"),
             Equals("run/loss.csv:2: lr: expected a finite number >= 0, got 'inf'"));
  CHECK_THAT(errorOf(kHeader + "1,1,0.5,0.1,-1,1\n"),
             Equals("run/loss.csv:2: grad_norm: expected a finite number >= 0, got '-1'"));
  CHECK_THAT(errorOf(kHeader + "1,1,0.5,0.1,1, 2\n"),
             Equals("run/loss.csv:2: samples_per_s: expected a finite number >= 0, got ' 2'"));
  CHECK_THAT(errorOf(kHeader + "1,1,0.5,0.1,1,1e999\n"),
             Equals("run/loss.csv:2: samples_per_s: expected a finite number >= 0, got '1e999'"));
  CHECK_THAT(errorOf(kHeader + "1,1,,0.1,1,1\n"),
             Equals("run/loss.csv:2: loss: expected a finite number >= 0, got ''"));
  // A Windows line end is not the header.
  CHECK(errorOf("stage,step,loss,lr,grad_norm,samples_per_s\r\n" + row).find(":1: expected") !=
        std::string::npos);
}

TEST_CASE("oscillation: ~0 for a smooth curve, the noise's amplitude, the same at any scale",
          "[train][loss]") {
  const auto smooth = train::summarizeLoss(series(1000, 1, 0));
  CHECK(smooth.window == 51);
  REQUIRE(smooth.oscillation);
  CHECK(*smooth.oscillation < 0.005);
  // The trend of the tail is the curve itself there: the mean of 0.05 + e^(-t/300), t from 900
  // to 999.
  CHECK(smooth.final_loss == Approx(0.05 + 0.04234).epsilon(0.01));

  const auto noisy = train::summarizeLoss(series(1000, 1, 0.1));
  REQUIRE(noisy.oscillation);
  CHECK(*noisy.oscillation == Approx(0.1).margin(0.005));
  CHECK(noisy.final_loss == Approx(smooth.final_loss).epsilon(0.01));

  const auto scaled = train::summarizeLoss(series(1000, 7, 0.1));
  REQUIRE(scaled.oscillation);
  CHECK(*scaled.oscillation == Approx(*noisy.oscillation).epsilon(1e-12));
  CHECK(scaled.final_loss == Approx(7 * noisy.final_loss).epsilon(1e-12));
}

TEST_CASE("oscillation: the window, stage boundaries and too few rows", "[train][loss]") {
  CHECK(train::summarizeLoss(series(100, 1, 0)).window == 5);
  CHECK(train::summarizeLoss(series(200, 1, 0)).window == 11);
  CHECK(train::summarizeLoss(series(2000, 1, 0)).window == 101);

  // A jump between stages is not oscillation: the trend does not smooth across it.
  auto rows = series(400, 1, 0);
  for (std::size_t i = 200; i < rows.size(); ++i) {
    rows[i].stage = 2;
    rows[i].loss = 5;
  }
  const auto s = train::summarizeLoss(rows);
  REQUIRE(s.oscillation);
  CHECK(*s.oscillation < 0.005);
  CHECK(s.trend[200] == Approx(5));
  CHECK(s.trend[199] < 1);
  CHECK(s.final_loss == Approx(5));

  const auto few = train::summarizeLoss(series(4, 1, 0.1));
  CHECK_FALSE(few.oscillation);
  CHECK(few.trend.size() == 4);
  CHECK(train::lossSummaryLine({"r", "r", "", {}}, few).find("oscillation n/a") !=
        std::string::npos);
}

TEST_CASE("loss figure: a panel per run, the stage filter and config's loss name",
          "[train][loss]") {
  const fsd::test::TempDir dir("loss-figure");
  std::filesystem::create_directories(dir / "a");
  std::filesystem::create_directories(dir / "b");
  std::ofstream(dir / "a/loss.csv") << kHeader << "1,1,0.9,0,0,0\n1,2,0.8,0,0,0\n2,3,0.7,0,0,0\n";
  std::ofstream(dir / "b/loss.csv") << kHeader << "1,1,0.5,0,0,0\n2,2,0.4,0,0,0\n";
  std::ofstream(dir / "b/train_config.json") << R"({"loss": "tw_mse", "steps": 3})";

  const auto a = train::loadLossRun(dir / "a", train::StageFilter::All);
  CHECK(a.name == "a");
  CHECK(a.loss_kind.empty());
  CHECK(a.rows.size() == 3);
  const auto b = train::loadLossRun(dir / "b/", train::StageFilter::Stage1);
  CHECK(b.name == "b");
  CHECK(b.loss_kind == "tw_mse");
  CHECK(b.rows.size() == 1);
  // A baseline's run minimises a cross-entropy, whatever the fsd loss field beside it says.
  std::filesystem::create_directories(dir / "c");
  std::ofstream(dir / "c/loss.csv") << kHeader << "1,1,0.5,0,0,0\n";
  std::ofstream(dir / "c/train_config.json")
      << R"({"loss": "tw_mse", "baseline": {"policy": "cma"}})";
  CHECK(train::loadLossRun(dir / "c", train::StageFilter::All).loss_kind == "cross_entropy");

  const std::string png = dir / "f.png";
  const auto summaries = train::writeLossFigure({a, b}, {}, png);
  CHECK(summaries.size() == 2);
  const cv::Mat img = cv::imread(png);
  CHECK(img.cols == 2 * train::kLossPanelWidth);
  CHECK(img.rows == train::kLossPanelHeight);

  std::ofstream(dir / "b/train_config.json") << R"({"loss": "l1"})";
  try {
    train::loadLossRun(dir / "b", train::StageFilter::All);
    FAIL("expected an error");
  } catch (const fsd::Error& e) {
    CHECK(std::string(e.what()) ==
          dir / "b/train_config.json" + ": /loss: expected \"mse\" or \"tw_mse\", got \"l1\"");
  }
}
