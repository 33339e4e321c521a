// The pieces of the compiled module fsdvln._core, one binding function per file, all called by
// module.cpp. Only python/src includes pybind11.
#pragma once

#include <pybind11/pybind11.h>

namespace fsd::python {

void bindEnv(pybind11::module_& m);   // env.cpp: Simulation (behind fsdvln.Env)
void bindSlow(pybind11::module_& m);  // slow.cpp: SlowEncoder (an fsd model's slow system)
void bindFast(pybind11::module_& m);  // fast.cpp: fast_sample (the fast system on given noise)

}  // namespace fsd::python
