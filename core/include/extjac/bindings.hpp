// The pieces of extjac._core bound from their own files.
#pragma once

#include <nanobind/nanobind.h>

#include "extjac/task.hpp"

namespace extjac {

// The Python ChartError of a singular chart (the message built by extjac.charts), and
// raising it; raise_error raises any Python exception object (the GIL held).
nanobind::object chart_error(const Chart &chart, const ChartSingular &sing);
[[noreturn]] void raise_chart_error(const Chart &chart, const ChartSingular &sing);
[[noreturn]] void raise_error(const nanobind::object &error);

// The geometric design's characteristic equation (geometric.cpp).
void bind_geometric(nanobind::module_ &m);

// The tracking integrator: DOP853 on Eq. 2 with the core's step (tracking.cpp).
void bind_tracking(nanobind::module_ &m);

// The fixed-rate controller's tick (controller.cpp, bind_controller.cpp).
void bind_controller(nanobind::module_ &m);

}  // namespace extjac
