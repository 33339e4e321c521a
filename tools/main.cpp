// fsdvln: the one command. Subcommands register themselves (tools/command.h); this file builds
// the command tree, runs it, and turns every failure into the one-line error of DESIGN.md.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <new>
#include <vector>

#include "core/error.h"
#include "tools/command.h"
#include "tools/parse_args.h"

namespace fsd::tools {
namespace {

struct Registered {
  std::string group;
  int order;
  SetupFn setup;
};

std::vector<Registered>& registry() {
  static std::vector<Registered> r;
  return r;
}

const std::map<std::string, std::string>& groupHelp() {
  static const std::map<std::string, std::string> help = {
      {"world", "make, inspect and look at worlds"},
      {"sim", "step a UAV through a world from the shell"},
      {"dataset", "build, summarise and verify navigation data sets"},
      {"model", "make and inspect agent models (both systems in one file)"},
      {"bench", "speed figures, medians over repeats (--json for fsdvln.bench/1)"},
      {"figure", "the paper's figures from runs (training loss curves)"},
      {"table", "the paper's result tables, Markdown and CSV (latency: Tables 2 and 3)"},
  };
  return help;
}

}  // namespace

bool registerCommand(const char* group, int order, SetupFn setup) {
  registry().push_back({group, order, setup});
  return true;
}

void printLine(const std::string& line) {
  std::cout << line << '\n' << std::flush;
}

void printText(const std::string& text) {
  std::string out;
  std::size_t begin = 0;
  while (begin < text.size()) {
    const std::size_t end = std::min(text.find('\n', begin), text.size());
    out += fsd::printable(text.substr(begin, end - begin));
    if (end < text.size()) out += '\n';
    begin = end + 1;
  }
  std::cout << out << std::flush;
}

namespace {

void printError(const std::string& message) {
  std::cerr << "fsdvln: error: " << fsd::printable(message) << '\n';
}

int run(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    printError(std::string(e.what()) + " (see --help)");
    return 2;
  } catch (const fsd::Error& e) {
    printError(e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    // An input too large for memory is bad input, not a bug in fsdvln.
    printError("out of memory (an input larger than this machine can hold?)");
    return 1;
  } catch (const std::filesystem::filesystem_error& e) {
    printError(e.what());
    return 1;
  } catch (const std::exception& e) {
    printError(std::string("internal error: ") + e.what());
    return 3;
  }
  return 0;
}

}  // namespace
}  // namespace fsd::tools

int main(int argc, char** argv) {
  using namespace fsd::tools;
  CLI::App app{"fsdvln: an aerial vision-language-navigation simulator and fast-slow agent"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "fsdvln " FSDVLN_VERSION);

  auto entries = registry();
  std::stable_sort(entries.begin(), entries.end(), [](const Registered& a, const Registered& b) {
    return a.group != b.group ? a.group < b.group : a.order < b.order;
  });
  std::map<std::string, CLI::App*> groups;
  for (const Registered& e : entries) {
    CLI::App* parent = &app;
    if (!e.group.empty()) {
      auto it = groups.find(e.group);
      if (it == groups.end()) {
        const auto help = groupHelp().find(e.group);
        CLI::App* g = app.add_subcommand(e.group, help == groupHelp().end() ? "" : help->second);
        g->require_subcommand(1);
        it = groups.emplace(e.group, g).first;
      }
      parent = it->second;
    }
    e.setup(*parent);
  }
  checkEveryFlag(app);

  const int code = run(app, argc, argv);
  if (const std::size_t dropped = fsd::warningsDropped()) {
    std::cerr << "fsdvln: warning: " << dropped << " more warning" << (dropped == 1 ? "" : "s")
              << " not shown\n";
  }
  return code;
}
