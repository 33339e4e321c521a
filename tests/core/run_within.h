// runFsdvln (tests/tools/run_command.h) under a time limit, for the cases that used to hang or run
// until memory ran out: coreutils' `timeout` ends the command, whose exit code then reads 124
// (137 if it had to be killed), and the test fails instead of hanging. `stdin_from` is a shell
// command whose output is piped in (a pipe, not a file); empty for no input.
#pragma once

#include <cstdlib>
#include <string>

#include "../tools/run_command.h"

namespace fsd::test {

inline CommandResult runFsdvlnWithin(int seconds, const std::string& args,
                                     const std::string& stdin_from = "") {
  const TempDir dir("e2e-within");
  const std::string out = dir / "out", err = dir / "err";
  const std::string limited = "timeout -k 5 " + std::to_string(seconds) + " '" + binaryPath() +
                              "' " + args + " >'" + out + "' 2>'" + err + "'";
  const std::string cmd =
      stdin_from.empty() ? limited + " </dev/null" : stdin_from + " | " + limited;
  const int status = std::system(cmd.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

}  // namespace fsd::test
