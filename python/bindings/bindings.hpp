#pragma once
// One binding function per C++ area; module.cpp only calls them.

#include <pybind11/pybind11.h>

#include <string>

namespace flexarm::python {

void bind_model(pybind11::module_& m);
void bind_nonlinear(pybind11::module_& m);
void bind_control(pybind11::module_& m);
void bind_sim(pybind11::module_& m);
void bind_riccati(pybind11::module_& m);
void bind_analysis(pybind11::module_& m);
void bind_limits(pybind11::module_& m);
void bind_shaping(pybind11::module_& m);

/// The index of a sensor name of _core.SENSORS (runtime::Sensor); InvalidArgument naming the
/// allowed ones otherwise (bind_sim.cpp).
int sensor_index(const std::string& name);

}  // namespace flexarm::python
