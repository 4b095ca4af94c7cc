// extjac._core.Controller: the compiled twin of extjac.controller.Controller. Arrays in
// and out through NumPy's C API (arrays.hpp); errors are the Python classes' own.
#include <nanobind/nanobind.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>

#include <chrono>
#include <limits>
#include <stdexcept>
#include <string>

#include "extjac/arrays.hpp"
#include "extjac/bindings.hpp"
#include "extjac/controller.hpp"
#include "extjac/deadline.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace extjac {

namespace {

// The controller with the buffers its arrays pass through.
struct BoundController {
  BoundController(const FrameTask &task, DesignKind kind, const std::shared_ptr<Augmenter> &augmenter,
                  const TickOptions &options)
      : core(task, kind, augmenter, options) {}
  Controller core;
  VectorXd y, q, x, anchor;
};

DesignKind kind_of(const std::string &kind) {
  if (kind == "pinv") return DesignKind::Pinv;
  if (kind == "extended") return DesignKind::Extended;
  if (kind == "posture") return DesignKind::Posture;
  throw std::invalid_argument("a controller's design is pinv, extended or posture, got '" + kind + "'");
}

const char *kind_name(DesignKind kind) {
  return kind == DesignKind::Pinv ? "pinv" : kind == DesignKind::Extended ? "extended" : "posture";
}

nb::object python(const char *module, const char *name) { return nb::module_::import_(module).attr(name); }

// The checks of extjac._validation (looked up once, kept for the life of the process).
nb::object as_point(nb::handle value, int size, const char *what) {
  static PyObject *check = nb::object(python("extjac._validation", "as_point")).release().ptr();
  return nb::borrow(check)(value, size, what);
}

nb::object as_points(nb::handle value, int size, const char *what) {
  static PyObject *check = nb::object(python("extjac._validation", "as_points")).release().ptr();
  return nb::borrow(check)(value, size, what);
}

// y into out: a float64 array (m,) of finite values is copied as it is; anything else
// goes through as_point, which raises the error the Python path raises for it.
void target_in(nb::handle y, int m, VectorXd &out) {
  auto *a = reinterpret_cast<PyArrayObject *>(y.ptr());
  if (PyArray_Check(y.ptr()) && PyArray_TYPE(a) == NPY_DOUBLE && PyArray_NDIM(a) == 1 && PyArray_DIM(a, 0) == m) {
    arrays::vector_in(y, m, "target", out);
    if (out.allFinite()) return;
  }
  arrays::vector_in(as_point(y, m, "target"), m, "target", out);
}

// Y (K, m) into out, checked as Controller.run checks it (as_points).
void targets_in(nb::handle Y, int m, RowMatrix &out) {
  auto *a = reinterpret_cast<PyArrayObject *>(Y.ptr());
  if (PyArray_Check(Y.ptr()) && PyArray_TYPE(a) == NPY_DOUBLE && PyArray_NDIM(a) == 2 && PyArray_DIM(a, 1) == m) {
    arrays::matrix_in(Y, PyArray_DIM(a, 0), m, "targets", out);
    if (out.allFinite()) return;
  }
  nb::object checked = as_points(Y, m, "targets")[0];
  auto *c = reinterpret_cast<PyArrayObject *>(checked.ptr());
  arrays::matrix_in(checked, PyArray_DIM(c, 0), m, "targets", out);
}

// The exception the reference's tick raises for this failure (the GIL held).
nb::object failure_error(const Controller &c, const TickFailure &f) {
  switch (f.kind) {
    case TickFailure::Kinematic:
    case TickFailure::Algorithmic: {
      const char *kind = f.kind == TickFailure::Kinematic ? "kinematic" : "algorithmic";
      nb::object record = python("extjac.status", "Singularity")(kind, f.condition, arrays::vector_out(f.x),
                                                                 c.options().cond_max, nb::none());
      return python("extjac.errors", "SingularityError")(record);
    }
    case TickFailure::Chart:
      return chart_error(c.task().chart(), f.sing);
    case TickFailure::Tracking:
      return python("extjac.errors", "TrackingError")(f.tick, f.residual, c.options().tracking_tolerance,
                                                      f.iterations);
    default:
      throw std::logic_error("no failure to report");
  }
}

double deadline_of(const Controller &c) {
  // only an augmenter that integrates (a geometric design) honours the caller's deadline
  return c.long_running() ? python_deadline() : std::numeric_limits<double>::infinity();
}

nb::object step(BoundController &b, nb::handle y) {
  Controller &c = b.core;
  target_in(y, c.m(), b.y);
  TickFailure failure;
  bool ok;
  {
    CallScope scope(deadline_of(c));
    ok = c.tick(b.y, failure);
  }
  if (!ok) raise_error(failure_error(c, failure));
  c.task().joint_map().q_of(c.x(), b.q);
  return arrays::vector_out(b.q);
}

nb::tuple run(BoundController &b, nb::handle targets) {
  using Clock = std::chrono::steady_clock;
  Controller &c = b.core;
  RowMatrix Y;
  targets_in(targets, c.m(), Y);
  const Eigen::Index K = Y.rows();
  RowMatrix X(K, c.n()), stats(K, 5);
  VectorXd seconds(K);
  TickFailure failure;
  Eigen::Index done = 0;
  const double deadline = deadline_of(c);
  {
    nb::gil_scoped_release release;
    CallScope scope(deadline);
    VectorXd y(c.m());
    for (; done < K; ++done) {
      y = Y.row(done).transpose();
      const Clock::time_point start = Clock::now();
      if (!c.tick(y, failure)) break;
      seconds[done] = std::chrono::duration<double>(Clock::now() - start).count();
      const TickStats &s = c.last();
      X.row(done) = c.x().transpose();
      stats.row(done) << s.iterations, s.residual, s.position_error, s.orientation_error, s.condition;
    }
  }
  nb::object error = done < K ? failure_error(c, failure) : nb::none();
  return nb::make_tuple(arrays::matrix_out(X.topRows(done)), arrays::matrix_out(stats.topRows(done)),
                        arrays::vector_out(seconds.head(done)), error);
}

}  // namespace

void bind_controller(nb::module_ &m) {
  nb::class_<BoundController>(m, "Controller")
      .def("__init__",
           [](BoundController *self, const FrameTask &task, const std::string &kind,
              std::shared_ptr<Augmenter> augmenter, double damping, double gain, double tolerance, int max_iterations,
              double tracking_tolerance, double cond_max) {
             const TickOptions o{damping, gain, tolerance, max_iterations, tracking_tolerance, cond_max};
             new (self) BoundController(task, kind_of(kind), augmenter, o);
           },
           "task"_a, "kind"_a, "augmenter"_a.none(), "damping"_a, "gain"_a, "tolerance"_a, "max_iterations"_a,
           "tracking_tolerance"_a, "cond_max"_a)
      .def_prop_ro("n", [](const BoundController &b) { return b.core.n(); })
      .def_prop_ro("m", [](const BoundController &b) { return b.core.m(); })
      .def_prop_ro("kind", [](const BoundController &b) { return kind_name(b.core.kind()); })
      .def("reset",
           [](BoundController &b, nb::handle x, nb::handle anchor, long tick) {
             arrays::vector_in(x, b.core.n(), "x", b.x);
             arrays::vector_in(anchor, b.core.anchor_size(), "anchor", b.anchor);
             CallScope scope;
             b.core.reset(b.x, b.anchor, tick);
           },
           "x"_a, "anchor"_a, "tick"_a)
      .def("state",
           [](const BoundController &b) {
             return nb::make_tuple(arrays::vector_out(b.core.x()), arrays::vector_out(b.core.anchor()),
                                   b.core.ticks());
           })
      .def("step", &step, "target"_a)
      .def("last",
           [](BoundController &b) {
             CallScope scope;
             const TickStats &s = b.core.last();
             return nb::make_tuple(arrays::vector_out(b.core.x()), s.iterations, s.residual, s.position_error,
                                   s.orientation_error, s.condition);
           })
      .def("run", &run, "targets"_a);
}

}  // namespace extjac
