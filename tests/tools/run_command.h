// Runs the built fsdvln for end-to-end tests: arguments in, exit code, stdout and stderr out.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "support/support.h"

namespace fsd::test {

struct CommandResult {
  int exit_code = -1;
  std::string out, err;
};

// `args` is appended to the binary's path as shell words; `input` is fed to stdin. With
// `timeout_s`, a run that takes longer is killed (exit code 124), so that a case that used to
// hang fails instead of stalling the suite.
inline CommandResult runFsdvln(const std::string& args, const std::string& input = "",
                               int timeout_s = 0) {
  const TempDir dir("e2e");
  const std::string in = dir / "in", out = dir / "out", err = dir / "err";
  std::ofstream(in) << input;
  const std::string limit = timeout_s > 0 ? "timeout " + std::to_string(timeout_s) + " " : "";
  const std::string cmd =
      limit + "'" + binaryPath() + "' " + args + " <'" + in + "' >'" + out + "' 2>'" + err + "'";
  const int status = std::system(cmd.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

inline int countLines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

}  // namespace fsd::test
