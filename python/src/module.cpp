// fsdvln._core: the compiled half of the Python package (python/fsdvln imports it). fsd::Error
// becomes ValueError carrying the line the command prints after "fsdvln: error: ".
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "agent/runtime/environment.h"
#include "agent/runtime/episode_runner.h"
#include "agent/runtime/policy.h"
#include "core/error.h"
#include "python/src/bindings.h"
#include "sim/episode.h"
#include "worlds/world_json.h"

namespace py = pybind11;

namespace {

// The C++ runner's cost per step with frames, for the Python bench (python/bench/env_step.py):
// runEpisode with a script and the run's camera, the frame of every waypoint rendered, as an
// evaluation renders them. One untimed run first (the GL context, its shaders and the world's
// meshes are made at the first frame); returns the seconds of each timed repeat's whole episode
// (reset included) and the steps it took.
py::tuple benchRunner(const std::string& episodes, int index, const std::vector<int>& actions,
                      int width, int height, int repeats) {
  const fsd::sim::Episode e = fsd::sim::loadEpisode(episodes, index);
  fsd::agent::EnvironmentConfig config;
  config.camera.width = width;
  config.camera.height = height;
  std::vector<fsd::sim::Action> script;
  for (int a : actions) {
    if (a < 0 || a > 7) throw fsd::Error("bench_runner: actions: expected ids 0-7");
    script.push_back(static_cast<fsd::sim::Action>(a));
  }
  std::vector<double> seconds;
  long long steps = 0;
  {
    py::gil_scoped_release release;
    fsd::agent::Environment env(fsd::worlds::loadWorld(e.world_path), config);
    const fsd::sim::ResolvedEpisode run = fsd::sim::resolveEpisode(e, {});
    fsd::agent::ScriptPolicy policy(script);
    fsd::agent::RunNeeds needs;
    needs.frames = true;
    long long sink = 0;
    for (int r = -1; r < repeats; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      const fsd::agent::RunResult result = fsd::agent::runEpisode(
          env, policy, run, needs,
          [&](const fsd::agent::StepView& v) { sink += v.frame ? v.frame->data[0] : 0; });
      if (r >= 0)
        seconds.push_back(
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      steps = static_cast<long long>(result.steps.size()) - 1;
    }
    (void)sink;
  }
  return py::make_tuple(seconds, steps);
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "fsdvln's simulator, renderer and fast system from Python (docs/python.md)";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const fsd::Error& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
  fsd::python::bindEnv(m);
  fsd::python::bindSlow(m);
  fsd::python::bindFast(m);
  m.def("bench_runner", &benchRunner, py::arg("episodes"), py::arg("index"), py::arg("actions"),
        py::arg("width"), py::arg("height"), py::arg("repeats"));
  m.attr("version") = FSDVLN_VERSION;
  m.attr("__all__") = py::make_tuple("Simulation", "SlowEncoder", "fast_sample", "fast_noise",
                                     "mix_seed", "bench_runner");
}
