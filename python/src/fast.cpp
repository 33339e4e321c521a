// fsdvln._core.fast_sample: the C++ fast system of an fsd model file on given inputs and a given
// initial noise x^K (fast::FastInference::sample with explicit noise), the reference that the
// PyTorch twin (python/examples/fsd_torch.py) is checked against by python/tests/test_twin.py.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "agent/fast/fast_system.h"
#include "agent/model/fsd_model.h"
#include "core/error.h"
#include "core/random.h"
#include "python/src/bindings.h"
#include "sim/actions.h"

namespace py = pybind11;

namespace fsd::python {
namespace {

using agent::model::FsdModel;
namespace fast = agent::fast;

// Loaded models by path, each with the mtime and size it was loaded at, so that a file written
// again (a training run's next save) is read again. Only touched with the GIL held.
struct CachedModel {
  std::filesystem::file_time_type mtime;
  std::uintmax_t size = 0;
  std::shared_ptr<const FsdModel> model;
};
constexpr std::size_t kMaxCachedModels = 8;

std::shared_ptr<const FsdModel> modelFor(const std::string& path) {
  static std::map<std::string, CachedModel> cache;
  std::error_code ec, ec2;
  const auto mtime = std::filesystem::last_write_time(path, ec);
  const auto size = std::filesystem::file_size(path, ec2);
  const bool stamped = !ec && !ec2;
  if (stamped) {
    const auto it = cache.find(path);
    if (it != cache.end() && it->second.mtime == mtime && it->second.size == size)
      return it->second.model;
  }
  std::shared_ptr<const FsdModel> model;
  try {
    py::gil_scoped_release release;
    model = std::make_shared<const FsdModel>(FsdModel::load(path));
  } catch (const Error& e) {
    throw py::value_error(e.what());
  }
  if (stamped) {
    if (cache.size() >= kMaxCachedModels && !cache.count(path)) cache.erase(cache.begin());
    cache[path] = {mtime, size, model};
  }
  return model;
}

std::string shapeText(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i)
    s += (i ? ", " : "") + std::to_string(a.shape(i)) + (a.ndim() == 1 ? "," : "");
  return s + ")";
}

std::string describe(const py::handle& o) {
  if (py::isinstance<py::array>(o)) {
    const py::array a = py::reinterpret_borrow<py::array>(o);
    return std::string(py::str(a.dtype())) + " array of shape " + shapeText(a);
  }
  return std::string(py::str(o.get_type().attr("__name__")));
}

// A float32 array [rows, cols] (rows < 0: any count from 1 to maxRows), any strides, every value
// finite, copied into a column-major [cols x rows] matrix: column j is row j of the array, the
// token-major layout of Python becoming the feature-major one of the C++.
nn::Mat<float> floatMatrix(const py::object& o, const std::string& name, int rows, int cols,
                           int maxRows, const std::string& meaning) {
  const std::string expected = "fast_sample: " + name + ": expected a float32 array of shape (" +
                               (rows < 0 ? std::string("M") : std::to_string(rows)) + ", " +
                               std::to_string(cols) + ") (" + meaning + ")";
  if (!py::isinstance<py::array>(o)) throw py::value_error(expected + ", got " + describe(o));
  const py::array a = py::reinterpret_borrow<py::array>(o);
  // equal, not is: a dtype equal to float32 need not be the same object.
  if (!a.dtype().equal(py::dtype::of<float>()) || a.ndim() != 2 || a.shape(1) != cols ||
      (rows >= 0 && a.shape(0) != rows) || a.shape(0) < 1 || a.shape(0) > maxRows)
    throw py::value_error(expected + ", got " + describe(o));
  const auto v = a.unchecked<float, 2>();
  nn::Mat<float> m(cols, a.shape(0));
  for (py::ssize_t r = 0; r < a.shape(0); ++r)
    for (py::ssize_t c = 0; c < cols; ++c) {
      const float x = v(r, c);
      if (!std::isfinite(x))
        throw py::value_error("fast_sample: " + name + "[" + std::to_string(r) + ", " +
                              std::to_string(c) + "] is " + std::to_string(x) +
                              "; expected a finite number");
      m(c, r) = x;
    }
  return m;
}

// A sequence (list, tuple, 1-D array), not a string.
py::sequence sequenceOf(const py::object& o, const std::string& name, const std::string& what) {
  if (!py::isinstance<py::sequence>(o) || py::isinstance<py::str>(o) ||
      py::isinstance<py::bytes>(o))
    throw py::value_error("fast_sample: " + name + ": expected " + what + ", got " + describe(o));
  return py::reinterpret_borrow<py::sequence>(o);
}

fast::StateVector stateVector(const py::object& o) {
  const std::string what = "a sequence of " + std::to_string(fast::kStateDim) +
                           " numbers (fast::StateVector: forward_m, left_m, up_m, sin_yaw, "
                           "cos_yaw, altitude_m, turns, since_turn_m, steps)";
  const py::sequence s = sequenceOf(o, "state", what);
  if (py::len(s) != std::size_t(fast::kStateDim))
    throw py::value_error("fast_sample: state: expected " + what + ", got " +
                          std::to_string(py::len(s)) + " items");
  fast::StateVector v{};
  for (int i = 0; i < fast::kStateDim; ++i) {
    const py::object item = s[std::size_t(i)];
    double x = 0;
    PyObject* f = PyNumber_Float(item.ptr());
    if (f) {
      x = PyFloat_AsDouble(f);
      Py_DECREF(f);
    } else {
      PyErr_Clear();
    }
    if (!f || !std::isfinite(x) || py::isinstance<py::str>(item))
      throw py::value_error("fast_sample: state[" + std::to_string(i) + "] (" +
                            fast::stateDimNames()[std::size_t(i)] +
                            "): expected a finite number, got " + std::string(py::repr(item)));
    v[std::size_t(i)] = x;
  }
  return v;
}

std::vector<sim::Action> actionList(const py::object& o) {
  const py::sequence s = sequenceOf(o, "previous", "a sequence of action ids 0-7, oldest first");
  std::vector<sim::Action> out;
  for (std::size_t i = 0; i < py::len(s); ++i) {
    const py::object item = s[i];
    std::optional<sim::Action> a;
    // Integers only (numpy's too, through __index__): 2.0 is not an action id.
    if (PyIndex_Check(item.ptr()) && !PyBool_Check(item.ptr())) {
      const long long id = PyLong_AsLongLong(item.ptr());
      if (PyErr_Occurred())
        PyErr_Clear();
      else if (id >= 0 && id < sim::kActionCount)
        a = sim::actionFromId(int(id));
    }
    if (!a)
      throw py::value_error("fast_sample: previous[" + std::to_string(i) +
                            "]: expected an action id 0-7 (" + sim::actionNameList() + "), got " +
                            std::string(py::repr(item)));
    out.push_back(*a);
  }
  return out;
}

py::dict fastSample(const std::string& modelPath, const py::object& vlsf, const py::object& state,
                    const py::object& previous, const py::object& noise) {
  const std::shared_ptr<const FsdModel> model = modelFor(modelPath);
  const auto& fc = model->config().fast;
  const int dim = model->config().slow.dim, H = fc.horizon;
  // DiTInference's context capacity (nn::DiTInference::Config::maxContextTokens).
  const int maxTokens = nn::DiTInference::Config{}.maxContextTokens;
  const nn::Mat<float> vl =
      floatMatrix(vlsf, "vlsf", -1, dim, maxTokens,
                  "tokens x the slow system's dim, M from 1 to " + std::to_string(maxTokens));
  const fast::StateVector s = stateVector(state);
  const std::vector<sim::Action> prev = actionList(previous);
  const nn::Mat<float> x = floatMatrix(noise, "noise", H, fast::kActionDim, H,
                                       "the model's horizon x action dims, normalised");
  fast::FastInference::Chunk chunk;
  try {
    py::gil_scoped_release release;
    fast::FastInference infer = model->fastInference();
    infer.setContext(vl);
    chunk = infer.sample(s, prev, x);
  } catch (const Error& e) {
    throw py::value_error(e.what());
  }
  py::array_t<float> normalized({H, fast::kActionDim});
  // Column-major [kActionDim x H] is row-major [H x kActionDim]: the same bytes.
  std::memcpy(normalized.mutable_data(), chunk.normalized.data(),
              sizeof(float) * std::size_t(chunk.normalized.size()));
  py::array_t<double> vectors({H, fast::kActionDim});
  auto vv = vectors.mutable_unchecked<2>();
  py::list actions;
  for (int h = 0; h < H; ++h) {
    for (int d = 0; d < fast::kActionDim; ++d)
      vv(h, d) = chunk.vectors[std::size_t(h)][std::size_t(d)];
    actions.append(sim::actionId(chunk.actions[std::size_t(h)]));
  }
  py::dict out;
  out["normalized"] = normalized;
  out["vectors"] = vectors;
  out["actions"] = actions;
  return out;
}

// A seed as the C++ takes it: any Python integer (NumPy's too) from 0 to 2^64 - 1, else a
// one-line ValueError rather than pybind11's listing of the overloads.
std::uint64_t seedOf(const py::object& o, const std::string& what) {
  const std::string expected = what + ": expected an integer from 0 to 2^64 - 1, got ";
  if (!PyIndex_Check(o.ptr()) || PyBool_Check(o.ptr()))
    throw py::value_error(expected + std::string(py::repr(o)));
  const py::int_ i = py::reinterpret_steal<py::int_>(PyNumber_Index(o.ptr()));
  const unsigned long long v = PyLong_AsUnsignedLongLong(i.ptr());
  if (PyErr_Occurred()) {
    PyErr_Clear();
    throw py::value_error(expected + std::string(py::repr(o)));
  }
  return v;
}

std::uint64_t mixSeedOf(const py::object& seed, const py::object& index) {
  return mixSeed(seedOf(seed, "mix_seed: seed"), seedOf(index, "mix_seed: index"));
}

// The x^K that the fsd policy's call with `seed` starts from: with the fsd policy's seeds
// (mix_seed), a Python fast system flies the C++ agent's flights. Drawn without building an
// inference path: it depends on the seed and the chunk length only.
py::array_t<float> fastNoise(const std::string& modelPath, const py::object& seedObject) {
  const std::uint64_t seed = seedOf(seedObject, "fast_noise: seed");
  const std::shared_ptr<const FsdModel> model = modelFor(modelPath);
  const nn::Mat<float> x = fast::seededNoise(seed, model->config().fast.horizon);
  py::array_t<float> out({int(x.cols()), int(x.rows())});
  std::memcpy(out.mutable_data(), x.data(), sizeof(float) * std::size_t(x.size()));
  return out;
}

}  // namespace

void bindFast(py::module_& m) {
  m.def("fast_noise", &fastNoise, py::arg("model_path"), py::arg("seed"),
        "float32 [H, 4]: the initial noise the C++ fast system draws for `seed` (the fsd "
        "policy's call at step t of episode i of an evaluation with seed S uses "
        "mix_seed(mix_seed(S, i), t)).");
  m.def("mix_seed", &mixSeedOf, py::arg("seed"), py::arg("index"),
        "The seed of item `index` of a run seeded `seed` (core/random.h's mixSeed).");
  m.def("fast_sample", &fastSample, py::arg("model_path"), py::arg("vlsf"), py::arg("state"),
        py::arg("previous"), py::arg("noise"),
        "The C++ fast system of an fsd model file on given inputs, from a given initial noise.\n\n"
        "vlsf: float32 [M, dim] (SlowEncoder.encode's VL_sf); state: the 9 raw state features "
        "(Env obs['state']); previous: the executed action ids, oldest first; noise: float32 "
        "[H, 4], the normalised x^K the K deterministic DDIM passes start from. Returns "
        "{'normalized': float32 [H, 4], 'vectors': float64 [H, 4] physical units, 'actions': "
        "[ids]}. Models are cached by path (reloaded when the file changes); bad inputs or "
        "a bad model file raise ValueError.");
}

}  // namespace fsd::python
