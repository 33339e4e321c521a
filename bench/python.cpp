// `fsdvln bench python`: fsdvln.Env.step against the C++ episode runner, per step with a 224 x
// 224 frame (python.runner_step_ms, python.env_step_ms, python.env_step_ratio; target: ratio
// <= 1.10). The figures can only be taken inside the interpreter, so the suite runs
// python/bench/env_step.py --json with the interpreter and the module this fsdvln was built with
// (python/CMakeLists.txt defines both), and reads its fsdvln.bench/1 back. --quick: 2 episodes,
// 3 repeats.
#include <sys/wait.h>

#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "bench/suite.h"
#include "core/error.h"

namespace fsd::bench {
namespace {

std::string quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::vector<BenchResult> benchPython(const BenchOptions& options) {
#if defined(FSDVLN_PYTHON_EXECUTABLE) && defined(FSDVLN_PYTHON_DIR)
  const int repeats = options.repeatsOr(9);
  const int episodes = options.quick ? 2 : 8;
  const std::string script = repositoryFile("python/bench/env_step.py");
  const std::string command = "PYTHONPATH=" + quoted(FSDVLN_PYTHON_DIR) + " " +
                              quoted(FSDVLN_PYTHON_EXECUTABLE) + " " + quoted(script) +
                              " --json --episodes " + std::to_string(episodes) + " --repeats " +
                              std::to_string(repeats);
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) throw Error("bench python: cannot start " + std::string(FSDVLN_PYTHON_EXECUTABLE));
  std::string text;
  char buffer[4096];
  for (std::size_t n; (n = fread(buffer, 1, sizeof buffer, pipe)) > 0;) text.append(buffer, n);
  const int status = pclose(pipe);
  if (status != 0)
    throw Error("bench python: " + script + " failed (exit " +
                std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) +
                "; its error is above)");
  const nlohmann::json doc = nlohmann::json::parse(text, nullptr, false);
  if (doc.is_discarded() || !doc.contains("results") || !doc["results"].is_array())
    throw Error("bench python: " + script + " did not print fsdvln.bench/1 JSON");
  std::vector<BenchResult> results;
  for (const nlohmann::json& r : doc["results"]) {
    BenchResult b;
    b.name = r.at("name").get<std::string>();
    b.value = r.at("value").get<double>();
    b.unit = r.at("unit").get<std::string>();
    b.repeats = r.at("repeats").get<int>();
    for (const auto& [key, value] : r.at("params").items()) {
      if (value.is_number_integer())
        b.params.push_back(param(key, value.get<long long>()));
      else if (value.is_number())
        b.params.push_back(param(key, value.get<double>()));
      else
        b.params.push_back(param(key, value.is_string() ? value.get<std::string>() : value.dump()));
    }
    results.push_back(std::move(b));
  }
  return results;
#else
  (void)options;
  throw Error(
      "bench python: this fsdvln was built without the Python module (configure with "
      "-DFSDVLN_PYTHON=ON; docs/python.md)");
#endif
}

}  // namespace

FSDVLN_BENCH_SUITE(70, "python",
                   "fsdvln.Env.step against the C++ episode runner per step, 224x224 frames "
                   "(python/bench/env_step.py in the module's interpreter)",
                   benchPython);

}  // namespace fsd::bench
