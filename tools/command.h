// How a subcommand joins the `fsdvln` command: each tools/cmd_*.cpp registers a setup function
// that adds its subcommand (options, help, callback) under a group such as "world" or "bench",
// or at the top level (group ""). Adding a subcommand is adding a file; tools/ only parses
// arguments and calls the libraries.
#pragma once

#include <string>

namespace CLI {
class App;
}

namespace fsd::tools {

using SetupFn = void (*)(CLI::App& parent);

// Called from a static initialiser; `order` sorts subcommands within a group for --help.
bool registerCommand(const char* group, int order, SetupFn setup);

// Prints a line of text to stdout and flushes, so that a pipe sees progress as it happens.
void printLine(const std::string& line);
// Prints text for people that carries what came from a file (ids, names): each line through
// fsd::printable, so that no escape code reaches the terminal and no line runs on for megabytes.
// A newline inside a field cannot be told from the line breaks here: make such fields printable
// before the text is put together. JSON needs neither: the JSON writer escapes control
// characters itself.
void printText(const std::string& text);

}  // namespace fsd::tools

#define FSDVLN_CONCAT_INNER(a, b) a##b
#define FSDVLN_CONCAT(a, b) FSDVLN_CONCAT_INNER(a, b)
// FSDVLN_COMMAND("world", 10, setupWorldInfo);
#define FSDVLN_COMMAND(group, order, setup)                      \
  static const bool FSDVLN_CONCAT(fsdvlnRegistered_, __LINE__) = \
      ::fsd::tools::registerCommand(group, order, setup)
