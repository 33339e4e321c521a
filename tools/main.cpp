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

#include "core/cluster.h"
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

// Under mpirun every rank runs the command; rank 0 speaks for the job.
void printLine(const std::string& line) {
  if (!fsd::cluster::isRoot()) return;
  std::cout << line << '\n' << std::flush;
}

void printText(const std::string& text) {
  if (!fsd::cluster::isRoot()) return;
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

// A failure only this rank may know of: named by the rank, and the job ended at once (every
// rank), so that no rank waits in a collective for this one.
[[noreturn]] void failAlone(const std::string& message, int code) {
  printError(fsd::cluster::rankName(fsd::cluster::rank()) + ": " + message);
  std::cerr << std::flush;
  fsd::cluster::abortAll(code);
}

int fail(const std::string& message, int code) {
  if (fsd::cluster::distributed()) failAlone(message, code);
  printError(message);
  return code;
}

int run(CLI::App& app, int argc, char** argv) {
  const bool root = fsd::cluster::isRoot();
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return root ? app.exit(e) : 0;
  } catch (const CLI::CallForAllHelp& e) {
    return root ? app.exit(e) : 0;
  } catch (const CLI::CallForVersion& e) {
    return root ? app.exit(e) : 0;
  } catch (const CLI::ParseError& e) {
    // The same argv on every rank: the same error on each, said once.
    if (root) printError(std::string(e.what()) + " (see --help)");
    return 2;
  } catch (const fsd::cluster::AgreedError& e) {
    // Every rank knows it (cluster::agree): said once, no abort needed.
    if (root) printError(e.what());
    return 1;
  } catch (const fsd::Error& e) {
    return fail(e.what(), 1);
  } catch (const std::bad_alloc&) {
    // An input too large for memory is bad input, not a bug in fsdvln.
    return fail("out of memory (an input larger than this machine can hold?)", 1);
  } catch (const std::filesystem::filesystem_error& e) {
    return fail(e.what(), 1);
  } catch (const std::exception& e) {
    return fail(std::string("internal error: ") + e.what(), 3);
  }
  return 0;
}

// The commands that split their work across the ranks of `mpirun -n R`; any other would only
// repeat itself R times into the same files.
bool runsAcrossRanks(int argc, char** argv) {
  std::vector<std::string> words;
  for (int i = 1; i < argc && words.size() < 2; ++i) {
    const std::string a = argv[i];
    if (a.rfind("-", 0) == 0) {
      if (a == "--help" || a == "-h" || a == "--version") return true;
      break;
    }
    words.push_back(a);
  }
  const std::string first = words.empty() ? "" : words[0];
  const std::string second = words.size() > 1 ? words[1] : "";
  if (first == "eval") return second != "merge";
  if (first == "safety") return second != "fuzz";
  if (first == "train") return true;
  if (first == "dataset") return second == "build";
  return first.empty();
}

}  // namespace
}  // namespace fsd::tools

int main(int argc, char** argv) {
  using namespace fsd::tools;
  fsd::cluster::init(&argc, &argv);
  struct Finalize {
    ~Finalize() { fsd::cluster::finalize(); }
  } finalize;
  if (!fsd::cluster::isRoot()) {
    // Every rank reads the same inputs: rank 0's warnings are the job's.
    fsd::setWarningSink([](const std::string&) {});
  }
  CLI::App app{"fsdvln: an aerial vision-language-navigation simulator and fast-slow agent"};
  app.require_subcommand(1);
  app.set_version_flag("--version",
                       std::string("fsdvln " FSDVLN_VERSION) +
                           (fsd::cluster::builtIn() ? " (with MPI)" : " (without MPI)"));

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
  if (const auto launch = fsd::cluster::launchedWithoutMpi(); launch.ranks > 1) {
    if (launch.rank == 0) {
      printError("started as " + std::to_string(launch.ranks) + " ranks by mpirun, but " +
                 fsd::cluster::kNotBuiltIn);
    }
    return 2;
  }
  if (fsd::cluster::distributed() && !runsAcrossRanks(argc, argv)) {
    if (fsd::cluster::isRoot()) {
      printError("this command runs as one process, not across the " +
                 std::to_string(fsd::cluster::size()) +
                 " ranks of mpirun (these do: eval, safety, dataset build, train)");
    }
    return 2;
  }

  const int code = run(app, argc, argv);
  if (const std::size_t dropped = fsd::warningsDropped()) {
    std::cerr << "fsdvln: warning: " << dropped << " more warning" << (dropped == 1 ? "" : "s")
              << " not shown\n";
  }
  return code;
}
