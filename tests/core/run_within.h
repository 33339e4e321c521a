// runFsdvln (tests/tools/run_command.h) under a time limit, for the cases that used to hang or run
// until memory ran out: coreutils' `timeout` ends the command, whose exit code then reads 124
// (137 if it had to be killed), and the test fails instead of hanging. `stdin_from` is a shell
// command whose output is piped in (a pipe, not a file); empty for no input.
#pragma once

#include <string>

#include "../tools/run_command.h"

namespace fsd::test {

inline CommandResult runFsdvlnWithin(int seconds, const std::string& args,
                                     const std::string& stdin_from = "") {
  const TempDir dir("e2e-within");
  const std::string limited =
      "timeout -k 5 " + std::to_string(seconds) + " '" + binaryPath() + "' " + args;
  return runShellLine(dir,
                      stdin_from.empty() ? limited + " </dev/null" : stdin_from + " | " + limited);
}

}  // namespace fsd::test
