// The Python module extjac._core: thin bindings; the checks live on the Python side,
// which passes finite float64 arrays of the right shapes.
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <thread>

#define EXTJAC_IMPORT_ARRAY  // this file imports NumPy's C API for the module (arrays.hpp)
#include "extjac/arrays.hpp"
#include "extjac/bindings.hpp"
#include "extjac/deadline.hpp"
#include "extjac/regulate.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace extjac {

using Vec = nb::DRef<const VectorXd>;
using Mat = nb::DRef<const MatrixXd>;
using IntMatrix = Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

double python_deadline() {
  // looked up once and kept for the life of the process (no destructor at exit)
  static PyObject *current = nb::object(nb::module_::import_("extjac._deadline").attr("current_deadline")).release().ptr();
  PyObject *value = PyObject_CallNoArgs(current);
  if (value == nullptr) throw nb::python_error();
  const double instant = PyFloat_AsDouble(value);
  Py_DECREF(value);
  return instant;
}

nb::object chart_error(const Chart &chart, const ChartSingular &sing) {
  // the message is built by extjac.charts, the same as the Python path's
  return nb::module_::import_("extjac.charts")
      .attr("core_singular_error")(chart.name, nb::make_tuple(sing.angles[0], sing.angles[1], sing.angles[2]),
                                   sing.measure);
}

[[noreturn]] void raise_error(const nb::object &error) {
  PyErr_SetObject(reinterpret_cast<PyObject *>(Py_TYPE(error.ptr())), error.ptr());
  throw nb::python_error();
}

[[noreturn]] void raise_chart_error(const Chart &chart, const ChartSingular &sing) {
  raise_error(chart_error(chart, sing));
}

namespace {

nb::object sign_of(const Step &s) { return s.sign == 0 ? nb::none() : nb::cast(double(s.sign)); }

nb::object step_tuple(const Step &s) { return nb::make_tuple(arrays::vector_out(s.dx), s.condition, sign_of(s)); }

// The hot one-point calls: arrays in and out through NumPy's C API (arrays.hpp).
nb::tuple value_and_jacobian(FrameTask &t, nb::handle x, nb::handle ref) {
  thread_local VectorXd xv, k, r;
  thread_local MatrixXd J;
  ChartSingular sing;
  CallScope scope;
  arrays::vector_in(x, t.n(), "x", xv);
  bool ok;
  if (ref.is_none()) {
    ok = t.value_and_jacobian(xv, nullptr, k, J, sing);
  } else {
    arrays::vector_in(ref, t.m(), "reference", r);
    ok = t.value_and_jacobian(xv, r.data(), k, J, sing);
  }
  if (!ok) raise_chart_error(t.chart(), sing);
  return nb::make_tuple(arrays::vector_out(k), arrays::matrix_out(J));
}

nb::object inverse_step(Inverse &inv, nb::handle x, nb::handle J, nb::handle v) {
  thread_local VectorXd xv, vv;
  thread_local RowMatrix Jr;
  thread_local MatrixXd Jm;
  if (!PyArray_Check(J.ptr()) || PyArray_NDIM(reinterpret_cast<PyArrayObject *>(J.ptr())) != 2)
    throw nb::type_error("J: expected a 2-d numpy array");
  auto *Ja = reinterpret_cast<PyArrayObject *>(J.ptr());
  const Eigen::Index m = PyArray_DIM(Ja, 0), n = PyArray_DIM(Ja, 1);
  arrays::vector_in(x, n, "x", xv);
  arrays::matrix_in(J, m, n, "J", Jr);
  arrays::vector_in(v, m, "v", vv);
  Jm = Jr;
  // a geometric map integrates its characteristics here: only then the deadline matters
  CallScope scope(inv.long_running() ? python_deadline() : std::numeric_limits<double>::infinity());
  return step_tuple(inv.step(xv, Jm, vv));
}

// One step of Eq. 2/3 at x: k, J, e = k − y, and J#(x) (dy − γ e), in one call.
nb::tuple ik_step(FrameTask &task, Inverse &inverse, nb::handle x, nb::handle y, nb::handle dy, double gamma) {
  thread_local VectorXd xv, yv, dyv, k, e;
  thread_local MatrixXd J;
  ChartSingular sing;
  arrays::vector_in(x, task.n(), "x", xv);
  arrays::vector_in(y, task.m(), "y", yv);
  if (dy.is_none()) {
    dyv.setZero(task.m());  // a regulation step
  } else {
    arrays::vector_in(dy, task.m(), "dy", dyv);
  }
  CallScope scope(inverse.long_running() ? python_deadline() : std::numeric_limits<double>::infinity());
  if (!task.value_and_jacobian(xv, yv.data(), k, J, sing)) raise_chart_error(task.chart(), sing);
  e = k - yv;
  const Step s = inverse.step(xv, J, dyv - gamma * e);
  return nb::make_tuple(arrays::vector_out(s.dx), s.condition, sign_of(s), arrays::matrix_out(J),
                        arrays::vector_out(e));
}

Chart make_chart(const std::string &name, double parameter) {
  if (name == "position") return Chart::position();
  if (name == "log") return Chart::log(parameter);
  return Chart::euler(name, parameter);
}

nb::tuple kinematics_batch(FrameTask &task, const RowMatrix &X, int threads) {
  RowMatrix pos, rot, jac;
  {
    nb::gil_scoped_release release;
    CallScope scope;
    task.kinematics_batch(X, pos, rot, jac, threads);
  }
  return nb::make_tuple(pos, rot, jac);
}

RowMatrix null_forms(FrameTask &task, const RowMatrix &X, const std::vector<int> &leaf, int threads) {
  RowMatrix W;
  nb::gil_scoped_release release;
  CallScope scope;
  task.null_forms(X, leaf, W, threads);
  return W;
}

nb::tuple regulate_one(FrameTask &task, Inverse &inverse, nb::handle x0, nb::handle y, double tol_p, double tol_o,
                       long max_iterations, double gain, nb::handle v_lower, nb::handle v_upper, bool clamp) {
  RegulationOptions o;
  o.tol_p = tol_p, o.tol_o = tol_o, o.max_iterations = max_iterations, o.gain = gain;
  VectorXd x, yv;
  arrays::vector_in(x0, task.n(), "x0", x);
  arrays::vector_in(y, task.m(), "y", yv);
  if (!v_lower.is_none()) {
    o.box = true;
    o.clamp = clamp;
    arrays::vector_in(v_lower, task.n(), "v_lower", o.v_lower);
    arrays::vector_in(v_upper, task.n(), "v_upper", o.v_upper);
  }
  Regulation r;
  const double deadline = python_deadline();
  {
    nb::gil_scoped_release release;
    CallScope scope(deadline);
    r = regulate(task, inverse, x, yv, o);
  }
  return nb::make_tuple(arrays::vector_out(r.x), r.status, r.iterations, r.err_p, r.err_o, r.condition, r.inside);
}

nb::tuple regulate_many(FrameTask &task, Inverse &inverse, const MatrixXd &X0, const MatrixXd &Y, double tol_p,
                        double tol_o, long max_iterations, double gain, nb::object v_lower, nb::object v_upper,
                        bool clamp, int threads) {
  const int N = static_cast<int>(X0.rows());
  RowMatrix X(N, task.n());
  Eigen::VectorXi status(N), inside(N);
  Eigen::Matrix<long, Eigen::Dynamic, 1> iterations(N);
  RowMatrix errors(N, 3);
  RegulationOptions o;
  o.tol_p = tol_p, o.tol_o = tol_o, o.max_iterations = max_iterations, o.gain = gain;
  if (!v_lower.is_none()) {
    o.box = true;
    o.clamp = clamp;
    arrays::vector_in(v_lower, task.n(), "v_lower", o.v_lower);
    arrays::vector_in(v_upper, task.n(), "v_upper", o.v_upper);
  }
  if (X0.cols() != task.n() || Y.cols() != task.m() || (Y.rows() != 1 && Y.rows() != N))
    throw nb::value_error("regulate_many: X0 must be (N, n) and Y (N, m) or (1, m)");
  auto work = [&](FrameTask &t, Inverse &inv, int begin, int end) {
    for (int a = begin; a < end; ++a) {
      const Regulation r = regulate(t, inv, X0.row(a).transpose(), Y.row(Y.rows() == 1 ? 0 : a).transpose(), o);
      X.row(a) = r.x.transpose();
      status[a] = r.status;
      inside[a] = r.inside;
      iterations[a] = r.iterations;
      errors(a, 0) = r.err_p, errors(a, 1) = r.err_o, errors(a, 2) = r.condition;
    }
  };
  const double deadline = python_deadline();
  {
    nb::gil_scoped_release release;
    CallScope scope(deadline);
    threads = std::max(1, std::min(threads, N));
    if (threads == 1) {
      work(task, inverse, 0, N);
    } else {
      // each thread its own Pinocchio data (the task's kept copies) and inverse (with its augmenter's state)
      std::vector<FrameTask *> tasks;
      for (int t = 0; t < threads; ++t) tasks.push_back(&task.worker(t));
      std::vector<std::shared_ptr<Inverse>> inverses;
      for (int t = 0; t < threads; ++t) inverses.push_back(inverse.clone());
      // an exception in a worker (e.g. singular forms of a geometric map) is kept and
      // raised here after the join: thrown out of a thread it would end the process
      std::vector<std::exception_ptr> failures(threads);
      std::vector<std::thread> pool;
      for (int t = 0; t < threads; ++t)
        pool.emplace_back([&, t] {
          try {
            work(*tasks[t], *inverses[t], N * t / threads, N * (t + 1) / threads);
          } catch (...) {
            failures[t] = std::current_exception();
          }
        });
      for (auto &th : pool) th.join();
      for (auto &f : failures)
        if (f) std::rethrow_exception(f);
    }
  }
  return nb::make_tuple(X, status, iterations, errors, inside);
}

}  // namespace

}  // namespace extjac

NB_MODULE(_core, m) {
  using namespace extjac;
  if (_import_array() < 0) throw nb::python_error();  // NumPy's C API (arrays.hpp)
  // the task maps and inverses cached by Python objects may outlive the module at exit
  nb::set_leak_warnings(false);
  m.doc() = "The compiled core of extjac (Pinocchio's C++ API); the Python modules are its reference.";
  m.attr("PINOCCHIO_VERSION") = EXTJAC_PINOCCHIO_VERSION;
  m.attr("SCREEN") = kScreen;

  nb::class_<FrameTask>(m, "FrameTask")
      .def("__init__",
           [](FrameTask *self, const std::string &model, int frame_id, const std::string &chart, double chart_parameter,
              const MatrixXd &T, const MatrixXd &Tinv, const VectorXd &c, const VectorXd &q0,
              const std::vector<int> &q_index, const std::vector<int> &v_index, const std::vector<bool> &unbounded,
              bool identity, bool affine) {
             JointMap map{T, Tinv, c, q0, q_index, v_index, unbounded, identity, affine};
             new (self) FrameTask(model, frame_id, make_chart(chart, chart_parameter), map);
           },
           "model"_a, "frame_id"_a, "chart"_a, "chart_parameter"_a, "T"_a, "Tinv"_a, "c"_a, "q0"_a, "q_index"_a,
           "v_index"_a, "unbounded"_a, "identity"_a, "affine"_a)
      .def_prop_ro("n", &FrameTask::n)
      .def_prop_ro("m", &FrameTask::m)
      .def("value_and_jacobian", &value_and_jacobian, "x"_a, "reference"_a.none())
      .def("spatial_jacobian",
           [](FrameTask &t, Vec x) {
             MatrixXd J;
             CallScope scope;
             t.spatial_jacobian(x, J);
             return RowMatrix(J);
           })
      .def("jacobian_derivative",
           [](FrameTask &t, Vec x, Vec u) {
             MatrixXd J, dJu;
             CallScope scope;
             t.jacobian_derivative(x, u, J, dJu);
             return nb::make_tuple(RowMatrix(J), RowMatrix(dJu));
           })
      .def("step", [](FrameTask &t, Inverse &inv, nb::handle x, nb::handle y, nb::handle dy,
                      double gamma) { return ik_step(t, inv, x, y, dy, gamma); },
           "inverse"_a, "x"_a, "y"_a, "dy"_a.none(), "gamma"_a)
      .def("kinematics_batch", &kinematics_batch, "X"_a, "threads"_a = 1)
      .def("null_forms", &null_forms, "X"_a, "leaf"_a, "threads"_a = 1);

  nb::class_<Augmenter>(m, "Augmenter")
      .def_prop_ro("n", &Augmenter::n)
      .def_prop_ro("r", &Augmenter::r)
      .def("value",
           [](Augmenter &a, nb::handle x) {
             VectorXd xv, h;
             arrays::vector_in(x, a.n(), "x", xv);
             {
               CallScope scope(a.long_running() ? python_deadline() : std::numeric_limits<double>::infinity());
               a.value(xv, h);
             }
             return arrays::vector_out(h);
           },
           "x"_a)
      .def("differential", [](Augmenter &a, Vec x) {
        MatrixXd Dh;
        CallScope scope(a.long_running() ? python_deadline() : std::numeric_limits<double>::infinity());
        a.differential(x, Dh);
        return RowMatrix(Dh);
      });
  nb::class_<Polynomial, Augmenter>(m, "Polynomial")
      .def(nb::init<const IntMatrix &, const MatrixXd &>(), "exponents"_a, "coefficients"_a);

  nb::class_<Inverse>(m, "Inverse")
      .def_prop_ro("cond_max", &Inverse::cond_max)
      .def("step", &inverse_step, "x"_a, "J"_a, "v"_a)
      .def("kinematic", &Inverse::kinematic);
  nb::class_<PseudoInverse, Inverse>(m, "PseudoInverse").def(nb::init<double, double>(), "cond_max"_a, "damping"_a);
  nb::class_<ExtendedJacobian, Inverse>(m, "ExtendedJacobian")
      .def(nb::init<std::shared_ptr<Augmenter>, double>(), "augmenter"_a, "cond_max"_a);
  m.def("extended_step", [](Mat J, Mat Dh, Vec v, double cond_max) {
    ExtendedWorkspace work;
    return step_tuple(extended_step(J, Dh, v, cond_max, work));
  });
  // the controller's screen (screen n): (condition, whether it is the bound on κ₁)
  m.def("extended_factor_bounded", [](Mat J, Mat Dh, double cond_max) {
    ExtendedWorkspace work;
    const double cond = extended_factor_bounded(J, Dh, cond_max, work, static_cast<double>(J.cols()));
    return nb::make_tuple(cond, work.bounded);
  });
  m.def("condition", [](Mat A) { return condition_2norm(A); });

  m.def("regulate", &regulate_one, "task"_a, "inverse"_a, "x0"_a, "y"_a, "tol_p"_a, "tol_o"_a, "max_iterations"_a,
        "gain"_a, "v_lower"_a.none(), "v_upper"_a.none(), "clamp"_a);
  m.def("regulate_many", &regulate_many, "task"_a, "inverse"_a, "X0"_a, "Y"_a, "tol_p"_a, "tol_o"_a,
        "max_iterations"_a, "gain"_a, "v_lower"_a.none(), "v_upper"_a.none(), "clamp"_a, "threads"_a);

  bind_geometric(m);
  bind_tracking(m);
  bind_controller(m);
}
