// Runs the built fsdvln for end-to-end tests: arguments in, exit code, stdout and stderr out.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>

#include "support/support.h"

namespace fsd::test {

struct CommandResult {
  int exit_code = -1;
  std::string out, err;
};

// Runs the shell line `line` (its stdin already given, by a redirection or a pipe) with the
// last command's stdout and stderr into files of `dir`.
inline CommandResult runShellLine(const TempDir& dir, const std::string& line) {
  const std::string out = dir / "out", err = dir / "err";
  const std::string cmd = line + " >'" + out + "' 2>'" + err + "'";
  const int status = std::system(cmd.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

// Runs `command` (shell words) with stdin from `in` and stdout, stderr into files of `dir`.
inline CommandResult runShell(const TempDir& dir, const std::string& command,
                              const std::string& in) {
  return runShellLine(dir, command + " <'" + in + "'");
}

// `args` is appended to the binary's path as shell words; `input` is fed to stdin. With
// `timeout_s`, a run that takes longer is killed (exit code 124), so that a case that used to
// hang fails instead of stalling the suite.
inline CommandResult runFsdvln(const std::string& args, const std::string& input = "",
                               int timeout_s = 0) {
  const TempDir dir("e2e");
  const std::string in = dir / "in";
  std::ofstream(in) << input;
  const std::string limit = timeout_s > 0 ? "timeout " + std::to_string(timeout_s) + " " : "";
  return runShell(dir, limit + "'" + binaryPath() + "' " + args, in);
}

// The same under `mpirun -n RANKS` (tests tagged [mpi]): as root (CI), and more ranks than
// cores (a 2-core machine runs 3).
inline CommandResult runFsdvlnMpi(int ranks, const std::string& args, int timeout_s = 600) {
  const TempDir dir("e2e-mpi");
  return runShell(dir,
                  "timeout " + std::to_string(timeout_s) +
                      " '" FSDVLN_MPIEXEC "' --allow-run-as-root --oversubscribe -n " +
                      std::to_string(ranks) + " '" + binaryPath() + "' " + args,
                  "/dev/null");
}

// How many lines of `err` are fsdvln's errors (mpirun adds its own words after a failed job).
inline int fsdvlnErrorLines(const std::string& err) {
  std::istringstream in(err);
  int n = 0;
  for (std::string line; std::getline(in, line);) n += line.rfind("fsdvln: error: ", 0) == 0;
  return n;
}

inline int countLines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

// What the model and eval tests fly: a data set of the demo world (20 episodes, seed 3; 0.3 s)
// in DIR/ds and an untrained model for its vocabulary (seed 5) in DIR/m.safetensors, both made
// by the command. The failing command's stderr when one fails, else "".
inline std::string makeDemoDatasetAndModel(const std::filesystem::path& dir) {
  const auto ds = runFsdvln("dataset build --worlds " + sourcePath("worlds/examples/demo.json") +
                            " --episodes 20 --seed 3 --quiet --out " + (dir / "ds").string());
  if (ds.exit_code != 0) return "dataset build: " + ds.err;
  const auto init = runFsdvln("model init --data " + (dir / "ds").string() + " --out " +
                              (dir / "m.safetensors").string() + " --seed 5");
  if (init.exit_code != 0) return "model init: " + init.err;
  return "";
}

// A test file's scratch folder: the demo data set and model (makeDemoDatasetAndModel) in a
// folder of its own per `name`, made on first use and kept for the test executable's run.
inline const std::filesystem::path& demoScratch(const std::string& name) {
  static std::map<std::string, std::unique_ptr<TempDir>> folders;
  std::unique_ptr<TempDir>& folder = folders[name];
  if (!folder) {
    auto made = std::make_unique<TempDir>(name);
    const std::string failed = makeDemoDatasetAndModel(made->path());
    if (!failed.empty()) throw std::runtime_error(failed);
    folder = std::move(made);
  }
  return folder->path();
}

}  // namespace fsd::test
