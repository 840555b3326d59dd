#pragma once

// teleopbench.run() and teleopbench.load_mcap() (issue 13): the closed loop of `teleopbench run` and the joint-state
// recordings it replays, from Python, returning numpy arrays.

#include <pybind11/pybind11.h>

namespace tb::python {

/// Adds run() and load_mcap() to the module.
void BindRun(pybind11::module_& m);

}  // namespace tb::python
