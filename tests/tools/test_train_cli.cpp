// `fsdvln train` and `fsdvln model accuracy` end to end: the tiny preset on the demo data set,
// a kill and a resume, and the bad inputs; under mpirun ([mpi]), the data-parallel run against
// the single process.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <vector>

#include "run_command.h"

namespace fs = std::filesystem;
using fsd::test::runFsdvln;

TEST_CASE("train: the tiny preset, stopped and resumed, ends with the uninterrupted bytes",
          "[gl]") {
  const fsd::test::TempDir dir("train-cli");
  REQUIRE(fsd::test::makeDemoDatasetAndModel(dir.path()) == "");
  const std::string ds = dir / "ds";
  const auto whole =
      runFsdvln("train --data " + ds + " --preset tiny --quiet --out " + (dir / "a"));
  INFO(whole.err);
  REQUIRE(whole.exit_code == 0);
  CHECK(whole.out.find("model.safetensors: 160 steps, final loss") != std::string::npos);
  for (const char* f : {"train_config.json", "loss.csv", "model.safetensors"})
    CHECK(fs::exists(dir / (std::string("a/") + f)));
  CHECK_FALSE(fs::exists(dir / "a/checkpoint.safetensors"));

  const auto cut = runFsdvln("train --data " + ds +
                             " --preset tiny --quiet --stop-after 70 --out " + (dir / "b"));
  REQUIRE(cut.exit_code == 0);
  CHECK(cut.out.find("stopped after step 70") != std::string::npos);
  CHECK(fs::exists(dir / "b/checkpoint.safetensors"));
  const auto again =
      runFsdvln("train --data " + ds + " --preset tiny --quiet --out " + (dir / "b"));
  CHECK(again.exit_code == 1);
  CHECK(again.err.find("exists; train into a new folder, or pass --resume") != std::string::npos);
  const auto resumed = runFsdvln(
      "train --data " + ds + " --preset tiny --quiet --resume --threads 1 --out " + (dir / "b"));
  REQUIRE(resumed.exit_code == 0);
  CHECK(fsd::test::slurp(dir / "a/model.safetensors") ==
        fsd::test::slurp(dir / "b/model.safetensors"));

  // The trained model reports its provenance and flies the accuracy check.
  const auto info = runFsdvln("model info " + (dir / "a/model.safetensors"));
  CHECK(info.out.find("\"made_by\":\"fsdvln train\"") != std::string::npos);
  const auto acc = runFsdvln("model accuracy " + (dir / "a/model.safetensors") + " --data " + ds +
                             "/val_seen.jsonl --seeds 3 --json");
  INFO(acc.err);
  REQUIRE(acc.exit_code == 0);
  CHECK(acc.out.find("\"schema\":\"fsdvln.accuracy/1\"") != std::string::npos);
  CHECK(acc.out.find("\"seeds\":3") != std::string::npos);
}

TEST_CASE("train refuses bad inputs with one line and writes nothing") {
  const fsd::test::TempDir dir("train-bad");
  const auto noSplit = runFsdvln("train --data " + dir.str() + " --out " + (dir / "run"));
  CHECK(noSplit.exit_code == 1);
  CHECK(noSplit.err.find("expected a data set folder with a train split (train.jsonl)") !=
        std::string::npos);
  CHECK_FALSE(fs::exists(dir / "run"));
  const auto preset = runFsdvln("train --data x --out y --preset huge");
  CHECK(preset.exit_code == 2);
  CHECK(preset.err.find("--preset") != std::string::npos);
  const auto threads = runFsdvln("train --data x --out y --threads 0");
  CHECK(threads.exit_code == 2);
  std::ofstream(dir / "bad.json")
      << R"({"schema": "fsdvln.train_config/1", "stage1": {"steps": -3}})";
  const auto config = runFsdvln("train --data x --out y --config " + (dir / "bad.json"));
  CHECK(config.exit_code == 1);
  CHECK(
      config.err.find("bad.json: /stage1/steps: expected an integer from 0 to 10000000, got -3") !=
      std::string::npos);
  const auto both =
      runFsdvln("train --data x --out y --preset tiny --config " + (dir / "bad.json"));
  CHECK(both.exit_code == 2);
  const auto resume = runFsdvln("train --data x --out " + (dir / "none") + " --resume");
  CHECK(resume.exit_code == 1);
}

TEST_CASE("train --model trains a baseline that eval and table 1 then fly", "[gl]") {
  const fsd::test::TempDir dir("train-baseline-cli");
  REQUIRE(fsd::test::makeDemoDatasetAndModel(dir.path()) == "");
  const std::string ds = dir / "ds";
  const auto s2s = runFsdvln("train --data " + ds +
                             " --model seq2seq --preset tiny --quiet --out " + (dir / "s2s"));
  INFO(s2s.err);
  REQUIRE(s2s.exit_code == 0);
  CHECK(s2s.out.find("s2s/model.safetensors: 60 steps, final loss") != std::string::npos);
  const auto rnd =
      runFsdvln("train --data " + ds + " --model random --quiet --out " + (dir / "rnd"));
  REQUIRE(rnd.exit_code == 0);
  const auto info = runFsdvln("model info " + (dir / "s2s/model.safetensors"));
  CHECK(info.exit_code == 0);
  CHECK(info.out.find("(fsdvln.baseline_model/1)\npolicy         seq2seq\n") != std::string::npos);
  const auto ev =
      runFsdvln("eval --data " + ds + "/val_seen.jsonl --policy seq2seq --model " +
                (dir / "s2s/model.safetensors") + " --limit 2 --quiet --out " + (dir / "ev"));
  INFO(ev.err);
  CHECK(ev.exit_code == 0);
  CHECK(ev.out.find("eval: 2 episodes") != std::string::npos);
  // The config names its baseline; --model must agree with it.
  std::ofstream(dir / "cma.json")
      << R"({"schema": "fsdvln.train_config/1", "preset": "tiny", "baseline": {"policy": "cma"}})";
  const auto clash = runFsdvln("train --data " + ds + " --model seq2seq --config " +
                               (dir / "cma.json") + " --out " + (dir / "clash"));
  CHECK(clash.exit_code == 1);
  CHECK(clash.err.find("the config of cma, not of --model seq2seq") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "clash"));
  const auto init = runFsdvln("train --data " + ds + " --model cma --preset tiny --init " +
                              (dir / "s2s/model.safetensors") + " --out " + (dir / "init"));
  CHECK(init.exit_code == 1);
  CHECK(init.err.find("--init") != std::string::npos);
  // Table 1 of two rows on one split, from the models just made.
  const auto t1 = runFsdvln("table 1 --data " + ds +
                            " --splits val_seen --rows random,seq2seq "
                            "--model random=" +
                            (dir / "rnd/model.safetensors") +
                            " --model seq2seq=" + (dir / "s2s/model.safetensors") +
                            " --limit 2 --quiet --out " + (dir / "t1"));
  INFO(t1.err);
  CHECK(t1.exit_code == 0);
  CHECK(t1.out.find("# Table 1") != std::string::npos);
  CHECK(fs::exists(dir / "t1/table1.csv"));
  const auto bad = runFsdvln("table 1 --data " + ds + " --model seq2seq --out " + (dir / "t1b"));
  CHECK(bad.exit_code == 2);
  CHECK(bad.err.find("--model: expected ROW=FILE") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "t1b"));
}

// ------------------------------------------------------------------------- under mpirun

namespace {

// `mpirun` with one rank per application context, each in its own working folder
// (dir/rank0, dir/rank1, ...) and `args` the same for each: a relative --out lands in the
// folder of the rank that writes it, so that a rank other than 0 writing anything shows.
fsd::test::CommandResult trainAcrossRanks(const fsd::test::TempDir& dir, int ranks,
                                          const std::string& args) {
  std::string cmd = "timeout 300 '" FSDVLN_MPIEXEC "' --allow-run-as-root --oversubscribe";
  for (int r = 0; r < ranks; ++r) {
    const std::string wd = dir / ("rank" + std::to_string(r));
    fs::create_directories(wd);
    cmd += std::string(r > 0 ? " :" : "") + " -n 1 --wdir '" + wd + "' '" +
           fsd::test::binaryPath() + "' " + args;
  }
  const std::string out = dir / "mpi.out", err = dir / "mpi.err";
  const int status = std::system((cmd + " </dev/null >'" + out + "' 2>'" + err + "'").c_str());
  fsd::test::CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = fsd::test::slurp(out);
  r.err = fsd::test::slurp(err);
  return r;
}

struct LossRow {
  int stage = 0, step = 0;
  double loss = 0, lr = 0, grad_norm = 0;
};

std::vector<LossRow> lossRows(const std::string& file) {
  std::istringstream in(fsd::test::slurp(file));
  std::string line;
  std::getline(in, line);
  std::vector<LossRow> rows;
  while (std::getline(in, line)) {
    LossRow r;
    if (std::sscanf(line.c_str(), "%d,%d,%lf,%lf,%lf", &r.stage, &r.step, &r.loss, &r.lr,
                    &r.grad_norm) == 5)
      rows.push_back(r);
  }
  return rows;
}

// Equal to float rounding: 1e-5 relative, beside the 6 decimals loss.csv prints.
bool close(double a, double b) {
  return std::abs(a - b) <= 1e-5 * std::max(std::abs(a), std::abs(b)) + 2e-6;
}

// The rows of two loss curves, the same steps with the same learning rate, and the loss and
// gradient norm equal to float rounding; "" or what differs.
std::string compareLoss(const std::string& a, const std::string& b) {
  const auto x = lossRows(a), y = lossRows(b);
  if (x.empty() || x.size() != y.size())
    return std::to_string(x.size()) + " rows against " + std::to_string(y.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    const LossRow &p = x[i], &q = y[i];
    if (p.stage != q.stage || p.step != q.step || p.lr != q.lr || !close(p.loss, q.loss) ||
        !close(p.grad_norm, q.grad_norm))
      return "row " + std::to_string(i + 1) + ": stage " + std::to_string(p.stage) + " step " +
             std::to_string(p.step) + ": loss " + std::to_string(p.loss) + " against " +
             std::to_string(q.loss) + ", grad_norm " + std::to_string(p.grad_norm) + " against " +
             std::to_string(q.grad_norm);
  }
  return "";
}

// Every F32 tensor of a safetensors file, by name.
std::map<std::string, std::vector<float>> tensors(const std::string& file) {
  const std::string bytes = fsd::test::slurp(file);
  std::map<std::string, std::vector<float>> out;
  if (bytes.size() < 8) return out;
  std::uint64_t n = 0;
  std::memcpy(&n, bytes.data(), 8);
  const auto header = nlohmann::json::parse(bytes.substr(8, n));
  for (const auto& [name, t] : header.items()) {
    if (name == "__metadata__" || t["dtype"] != "F32") continue;
    const auto begin = t["data_offsets"][0].get<std::size_t>(),
               end = t["data_offsets"][1].get<std::size_t>();
    std::vector<float> v((end - begin) / 4);
    std::memcpy(v.data(), bytes.data() + 8 + n + begin, end - begin);
    out[name] = std::move(v);
  }
  return out;
}

// Two models' weights: the same tensors, close (the float rounding of a few dozen steps that
// AdamW carries on: measured ~1e-5 relative, ~1e-4 the largest difference).
void checkWeightsClose(const std::string& a, const std::string& b) {
  const auto x = tensors(a), y = tensors(b);
  REQUIRE(!x.empty());
  REQUIRE(x.size() == y.size());
  double diff = 0, norm = 0, largest = 0;
  for (const auto& [name, v] : x) {
    const auto it = y.find(name);
    REQUIRE(it != y.end());
    REQUIRE(it->second.size() == v.size());
    for (std::size_t i = 0; i < v.size(); ++i) {
      const double d = double(v[i]) - double(it->second[i]);
      diff += d * d;
      norm += double(v[i]) * double(v[i]);
      largest = std::max(largest, std::abs(d));
    }
  }
  INFO(a << " against " << b << ": relative difference " << std::sqrt(diff / norm) << ", largest "
         << largest);
  CHECK(std::sqrt(diff / norm) < 2e-4);
  CHECK(largest < 2e-3);
}

// The tiny model, both stages, a loss.csv row every step.
std::string writeMpiConfig(const fsd::test::TempDir& dir) {
  const std::string file = dir / "few.json";
  std::ofstream(file) << R"({"schema": "fsdvln.train_config/1", "preset": "tiny",
    "stage1": {"steps": 20, "warmup": 5}, "stage2": {"steps": 10, "warmup": 2},
    "log_every": 1, "checkpoint_every": 8})";
  return file;
}

std::string makeDemoDataset(const fsd::test::TempDir& dir) {
  const auto ds =
      runFsdvln("dataset build --worlds " + fsd::test::sourcePath("worlds/examples/demo.json") +
                " --episodes 20 --seed 3 --quiet --out " + (dir / "ds"));
  return ds.exit_code == 0 ? "" : ds.err;
}

bool emptyFolder(const std::string& path) {
  return fs::is_directory(path) && fs::is_empty(path);
}

}  // namespace

TEST_CASE(
    "train under mpirun -n 2: the single process's loss curve to float rounding, the weights "
    "close, rank 0 alone writing, resumed under another rank count",
    "[mpi][train]") {
  const fsd::test::TempDir dir("train-mpi");
  REQUIRE(makeDemoDataset(dir) == "");
  const std::string config = writeMpiConfig(dir);
  const std::string args = "train --data " + (dir / "ds") + " --config " + config + " --quiet ";
  const auto plain = runFsdvln(args + "--threads 2 --out " + (dir / "plain"));
  INFO(plain.err);
  REQUIRE(plain.exit_code == 0);
  const std::string plainModel = dir / "plain/model.safetensors";

  SECTION("the same batch split over two ranks") {
    const auto two = trainAcrossRanks(dir, 2, args + "--threads 1 --out run");
    INFO(two.err);
    REQUIRE(two.exit_code == 0);
    CHECK(two.out.find("run/model.safetensors: 30 steps, final loss") != std::string::npos);
    CHECK(two.out.find(", 2 ranks: ") != std::string::npos);
    CHECK(fsd::test::countLines(two.out) == 1);
    INFO(compareLoss(dir / "plain/loss.csv", dir / "rank0/run/loss.csv"));
    CHECK(compareLoss(dir / "plain/loss.csv", dir / "rank0/run/loss.csv") == "");
    checkWeightsClose(plainModel, dir / "rank0/run/model.safetensors");
    std::set<std::string> files;
    for (const auto& e : fs::directory_iterator(dir / "rank0/run"))
      files.insert(e.path().filename().string());
    CHECK(files == std::set<std::string>{"loss.csv", "model.safetensors", "train_config.json"});
    CHECK(emptyFolder(dir / "rank1"));
    // For a given rank count the bytes do not depend on the threads.
    const auto threads = trainAcrossRanks(dir, 2, args + "--threads 2 --out run2");
    REQUIRE(threads.exit_code == 0);
    CHECK(fsd::test::slurp(dir / "rank0/run/model.safetensors") ==
          fsd::test::slurp(dir / "rank0/run2/model.safetensors"));
    CHECK(emptyFolder(dir / "rank1"));
  }
  SECTION("cut under two ranks inside stage 1, resumed by one process") {
    const auto cut = trainAcrossRanks(dir, 2, args + "--threads 1 --stop-after 12 --out run");
    INFO(cut.err);
    REQUIRE(cut.exit_code == 0);
    CHECK(cut.out.find("run: stopped after step 12") != std::string::npos);
    CHECK(fs::exists(dir / "rank0/run/checkpoint.safetensors"));
    CHECK(emptyFolder(dir / "rank1"));
    const auto resumed = runFsdvln(args + "--resume --out " + (dir / "rank0/run"));
    INFO(resumed.err);
    REQUIRE(resumed.exit_code == 0);
    CHECK(compareLoss(dir / "plain/loss.csv", dir / "rank0/run/loss.csv") == "");
    checkWeightsClose(plainModel, dir / "rank0/run/model.safetensors");
  }
  SECTION("cut by one process inside stage 2, resumed under two ranks") {
    // Rank 1 sees no run folder: rank 0 reads the checkpoint for both.
    const auto cut = runFsdvln(args + "--stop-after 25 --out " + (dir / "rank0/run"));
    REQUIRE(cut.exit_code == 0);
    const auto resumed = trainAcrossRanks(dir, 2, args + "--threads 1 --resume --out run");
    INFO(resumed.err);
    REQUIRE(resumed.exit_code == 0);
    CHECK(compareLoss(dir / "plain/loss.csv", dir / "rank0/run/loss.csv") == "");
    checkWeightsClose(plainModel, dir / "rank0/run/model.safetensors");
    CHECK_FALSE(fs::exists(dir / "rank0/run/checkpoint.safetensors"));
    CHECK(emptyFolder(dir / "rank1"));
  }
}

TEST_CASE(
    "train under mpirun: a batch that does not split over the ranks and a run folder "
    "that exists are refused with one line, every rank stopping",
    "[mpi][train]") {
  const fsd::test::TempDir dir("train-mpi-bad");
  REQUIRE(makeDemoDataset(dir) == "");
  const std::string args =
      "train --data " + (dir / "ds") + " --preset tiny --quiet --threads 1 --out ";
  // The tiny preset's batch is 4 episode groups.
  const auto three = fsd::test::runFsdvlnMpi(3, args + (dir / "three"), 120);
  CHECK(three.exit_code == 1);
  INFO(three.err);
  CHECK(three.err.find("fsdvln: error: train config: /stage1/episodes: expected a multiple of "
                       "the 3 ranks of mpirun -n 3 (each rank takes an equal share of a batch's "
                       "episode groups), got 4\n") != std::string::npos);
  const auto count = [](const std::string& s) {
    std::size_t n = 0;
    for (std::size_t at = s.find("fsdvln: error:"); at != std::string::npos;
         at = s.find("fsdvln: error:", at + 1))
      ++n;
    return n;
  };
  CHECK(count(three.err) == 1);
  CHECK_FALSE(fs::exists(dir / "three"));
  fs::create_directories(dir / "exists");
  const auto exists = fsd::test::runFsdvlnMpi(2, args + (dir / "exists"), 120);
  CHECK(exists.exit_code == 1);
  INFO(exists.err);
  CHECK(exists.err.find("fsdvln: error: rank 0 of 2: " + (dir / "exists") +
                        ": exists; train into a new folder, or pass --resume") !=
        std::string::npos);
  CHECK(count(exists.err) == 1);
  CHECK(emptyFolder(dir / "exists"));
}

TEST_CASE("baselines train under mpirun -n 2 to the single process's loss curve", "[mpi][train]") {
  const fsd::test::TempDir dir("train-mpi-baseline");
  REQUIRE(makeDemoDataset(dir) == "");
  for (const std::string model : {"reactive", "seq2seq"}) {
    INFO(model);
    const std::string args = "train --data " + (dir / "ds") + " --model " + model +
                             " --preset tiny --quiet --threads 1 --out ";
    const auto plain = runFsdvln(args + (dir / ("plain-" + model)));
    REQUIRE(plain.exit_code == 0);
    const auto two = trainAcrossRanks(dir, 2, args + model);
    INFO(two.err);
    REQUIRE(two.exit_code == 0);
    CHECK(compareLoss(dir / ("plain-" + model + "/loss.csv"),
                      dir / ("rank0/" + model + "/loss.csv")) == "");
    checkWeightsClose(dir / ("plain-" + model + "/model.safetensors"),
                      dir / ("rank0/" + model + "/model.safetensors"));
    CHECK(emptyFolder(dir / "rank1"));
  }
}
