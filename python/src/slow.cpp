// fsdvln._core.SlowEncoder: the C++ slow system of an fsd model file (text once per episode,
// then VL_sf per frame), so that a Python policy can put its own fast system (the PyTorch twin,
// python/examples/fsd_torch.py) behind the semantic features the C++ agent uses.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstring>
#include <memory>
#include <string>

#include "agent/model/fsd_model.h"
#include "agent/slow/slow_system.h"
#include "core/error.h"
#include "python/src/bindings.h"
#include "sim/episode.h"

namespace py = pybind11;

namespace fsd::python {
namespace {

class SlowEncoder {
 public:
  explicit SlowEncoder(const std::string& path) {
    py::gil_scoped_release release;
    model_ = std::make_shared<const agent::model::FsdModel>(agent::model::FsdModel::load(path));
  }

  int size() const { return model_->config().slow.image_size; }
  int dim() const { return model_->config().slow.dim; }
  int queries() const { return model_->config().slow.queries; }
  py::dict camera() const {
    // The camera FsdPolicy renders its frames with: the default one at the model's input size.
    py::dict d;
    d["width"] = size();
    d["height"] = size();
    d["fov_deg"] = 90.0;
    d["pitch_deg"] = -10.0;
    return d;
  }

  void reset(const std::string& instruction) {
    sim::requireLength("SlowEncoder.reset", "instruction", instruction, sim::kMaxInstructionChars);
    py::gil_scoped_release release;
    text_ = model_->net.slow.encodeText(model_->tokenize(instruction));
    hasText_ = true;
  }

  // VL_sf of one frame, [queries, dim] float32 (token-major: row m is token m).
  py::array_t<float> encode(const py::object& rgb) {
    if (!hasText_) throw Error("SlowEncoder.encode: call reset(instruction) first");
    const int s = size();
    const std::string expected =
        "SlowEncoder.encode: rgb: expected a C-contiguous uint8 array of " + std::to_string(s) +
        " x " + std::to_string(s) + " x 3 (the model's input size: Env(camera=encoder.camera))";
    if (!py::isinstance<py::array>(rgb))
      throw Error(expected + ", got " + std::string(py::str(rgb.get_type().attr("__name__"))));
    const py::array a = py::reinterpret_borrow<py::array>(rgb);
    if (!a.dtype().equal(py::dtype::of<std::uint8_t>()) || a.ndim() != 3 || a.shape(0) != s ||
        a.shape(1) != s || a.shape(2) != 3 || !(a.flags() & py::array::c_style)) {
      std::string shape;
      for (py::ssize_t i = 0; i < a.ndim(); ++i)
        shape += (i ? " x " : "") + std::to_string(a.shape(i));
      throw Error(expected + ", got a " + std::string(py::str(a.dtype())) + " array of " + shape +
                  ((a.flags() & py::array::c_style) ? "" : " (not C-contiguous)"));
    }
    py::array_t<float> out({queries(), dim()});
    const auto* data = static_cast<const std::uint8_t*>(a.data());
    float* dst = out.mutable_data();
    {
      py::gil_scoped_release release;
      const nn::Mat<float> vl = model_->net.slow.encodeFrame(text_, {data, s, s, long(3 * s)});
      // Column-major [dim x M] is row-major [M x dim]: the same bytes.
      std::memcpy(dst, vl.data(), sizeof(float) * std::size_t(vl.size()));
    }
    return out;
  }

 private:
  std::shared_ptr<const agent::model::FsdModel> model_;
  agent::slow::TextCache<float> text_;
  bool hasText_ = false;
};

}  // namespace

void bindSlow(py::module_& m) {
  py::class_<SlowEncoder>(m, "SlowEncoder",
                          "The slow system of an fsd model file: reset(instruction), then "
                          "encode(rgb) -> VL_sf [queries, dim] float32 (docs/python.md)")
      .def(py::init<const std::string&>(), py::arg("model"))
      .def_property_readonly("size", &SlowEncoder::size)
      .def_property_readonly("dim", &SlowEncoder::dim)
      .def_property_readonly("queries", &SlowEncoder::queries)
      .def_property_readonly("camera", &SlowEncoder::camera)
      .def("reset", &SlowEncoder::reset, py::arg("instruction"))
      .def("encode", &SlowEncoder::encode, py::arg("rgb"));
}

}  // namespace fsd::python
