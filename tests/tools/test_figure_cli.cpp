// `fsdvln figure loss` end to end: a PNG of one panel per run and a line per run, and the
// one-line errors that write nothing.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "run_command.h"

using fsd::test::countLines;
using fsd::test::runFsdvln;
namespace fs = std::filesystem;

namespace {

// A run folder whose loss decays over `steps` steps, the last third in stage 2, alternating
// by +-noise about its trend.
std::string makeRun(const fsd::test::TempDir& dir, const std::string& name, double noise,
                    const std::string& config = "") {
  const fs::path run = dir.path() / name;
  fs::create_directories(run);
  std::ofstream csv(run / "loss.csv");
  csv << "stage,step,loss,lr,grad_norm,samples_per_s\n";
  const int steps = 300;
  for (int s = 1; s <= steps; ++s) {
    const double loss = (0.1 + std::exp(-s / 80.0)) * (1 + (s % 2 ? noise : -noise));
    csv << (s <= 2 * steps / 3 ? 1 : 2) << "," << s << "," << loss << ",0.0001,1.5,100\n";
  }
  if (!config.empty()) std::ofstream(run / "train_config.json") << config;
  return run.string();
}

}  // namespace

TEST_CASE("figure loss draws a panel per run and prints a line per run", "[cli][figure]") {
  const fsd::test::TempDir dir("figure-cli");
  const std::string mse = makeRun(dir, "mse", 0.2, R"({"loss": "mse"})");
  const std::string tw = makeRun(dir, "tw", 0.02, R"({"loss": "tw_mse"})");
  const std::string png = dir / "fig5.png";
  const auto r = runFsdvln("figure loss " + mse + " " + tw + " --out " + png);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.err.empty());
  CHECK(countLines(r.out) == 3);
  CHECK(r.out.find(mse + ": 300 rows, final loss ") == 0);
  CHECK(r.out.find(tw + ": 300 rows, final loss ") != std::string::npos);
  // The window is 15 rows: an odd count of alternating signs leaves 1/15 of the noise in the
  // trend, so the measure is near the noise's amplitude, not exactly it.
  const auto oscillation = [&](const std::string& run) {
    const std::size_t at = r.out.find("oscillation ", r.out.find(run + ":"));
    return at == std::string::npos ? -1.0 : std::stod(r.out.substr(at + 12));
  };
  INFO(r.out);
  CHECK(oscillation(mse) == Approx(0.2).margin(0.02));
  CHECK(oscillation(tw) == Approx(0.02).margin(0.002));
  CHECK(r.out.find("wrote " + png) != std::string::npos);
  const cv::Mat img = cv::imread(png);
  REQUIRE_FALSE(img.empty());
  CHECK(img.cols == 2 * 560);
  CHECK(img.rows == 420);

  const std::string one = dir / "stage2.png";
  const auto s2 = runFsdvln("figure loss " + mse + " --stage 2 --log --out " + one);
  INFO(s2.err);
  REQUIRE(s2.exit_code == 0);
  CHECK(s2.out.find(mse + ": 100 rows") == 0);
  CHECK(cv::imread(one).cols == 560);
}

TEST_CASE("figure loss refuses bad inputs with one line and writes nothing", "[cli][figure]") {
  const fsd::test::TempDir dir("figure-cli-bad");
  const std::string good = makeRun(dir, "good", 0.1);
  const std::string png = dir / "out.png";
  auto oneLine = [&](const std::string& args, int code, const std::string& message) {
    const auto r = runFsdvln("figure loss " + args);
    INFO(args << "\n" << r.err);
    CHECK(r.exit_code == code);
    CHECK(countLines(r.err) == 1);
    CHECK(r.err.find(message) != std::string::npos);
    CHECK(r.out.empty());
    CHECK_FALSE(fs::exists(png));
  };
  oneLine("--out " + png, 2, "RUN");
  oneLine(good + " --out " + png + " --stage 3", 2,
          "--stage: expected one of 1, 2, all, got \"3\"");
  fs::create_directories(dir / "empty");
  oneLine(good + " " + (dir / "empty") + " --out " + png, 1,
          "fsdvln: error: " + (dir / "empty/loss.csv") + ": cannot open");
  fs::create_directories(dir / "blank");
  std::ofstream(dir / "blank/loss.csv");
  oneLine((dir / "blank") + " --out " + png, 1,
          "fsdvln: error: " + (dir / "blank/loss.csv") + ":1: expected the header");
  fs::create_directories(dir / "header");
  std::ofstream(dir / "header/loss.csv") << "stage,step,loss,lr,grad_norm,samples_per_s\n";
  oneLine((dir / "header") + " --out " + png, 1,
          (dir / "header/loss.csv") + ": expected at least one row after the header, got none");
  fs::create_directories(dir / "bad");
  std::ofstream(dir / "bad/loss.csv") << "stage,step,loss,lr,grad_norm,samples_per_s\n"
                                      << "1,1,0.5,0.1,1,1\n1,2,oops,0.1,1,1\n";
  oneLine((dir / "bad") + " --out " + png, 1,
          (dir / "bad/loss.csv") + ":3: loss: expected a finite number >= 0, got 'oops'");
  fs::create_directories(dir / "zero");
  std::ofstream(dir / "zero/loss.csv") << "stage,step,loss,lr,grad_norm,samples_per_s\n"
                                       << "1,1,0.5,0.1,1,1\n1,2,0,0.1,1,1\n";
  oneLine((dir / "zero") + " --log --out " + png, 1,
          (dir / "zero/loss.csv") + ":3: loss: expected a number > 0 for a log axis (--log)");
  oneLine(good + " --out " + (dir / "nowhere/out.png"), 1, "nowhere/out.png: cannot write");
}
