// NumPy arrays in and out of the hot bindings through NumPy's C API: nanobind's own
// conversion makes each returned array through numpy.asarray, which costs more than a
// whole task-map evaluation. The API's table is one for the module: bindings.cpp
// defines EXTJAC_IMPORT_ARRAY and imports it; every other file only uses it.
#pragma once

#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#define PY_ARRAY_UNIQUE_SYMBOL extjac_numpy_api
#ifndef EXTJAC_IMPORT_ARRAY
#define NO_IMPORT_ARRAY
#endif
#include <nanobind/nanobind.h>
#include <numpy/arrayobject.h>

#include <Eigen/Core>
#include <cstring>
#include <string>

namespace extjac::arrays {

namespace nb = nanobind;

// Copy `size` float64 values of a NumPy array (any shape) into out. A C-contiguous
// float64 array (what the Python side passes) is read in place; anything else goes
// through NumPy's conversion, and TypeError names `what` if that fails or the size differs.
template <class Out>
void copy_in(nb::handle h, Eigen::Index size, const char *what, Out &out) {
  PyObject *o = h.ptr();
  nb::object converted;
  if (!(PyArray_Check(o) && PyArray_TYPE(reinterpret_cast<PyArrayObject *>(o)) == NPY_DOUBLE &&
        PyArray_IS_C_CONTIGUOUS(reinterpret_cast<PyArrayObject *>(o)))) {
    PyObject *c = PyArray_FROMANY(o, NPY_DOUBLE, 0, 0, NPY_ARRAY_CARRAY_RO);
    if (c == nullptr) throw nb::python_error();
    converted = nb::steal(c);
    o = c;
  }
  auto *a = reinterpret_cast<PyArrayObject *>(o);
  if (PyArray_SIZE(a) != size)
    throw nb::type_error((std::string(what) + ": expected " + std::to_string(size) + " values, got " +
                          std::to_string(PyArray_SIZE(a)))
                             .c_str());
  std::memcpy(out.data(), PyArray_DATA(a), sizeof(double) * size);
}

inline void vector_in(nb::handle h, Eigen::Index n, const char *what, Eigen::VectorXd &out) {
  out.resize(n);
  copy_in(h, n, what, out);
}

// Into a row-major matrix of shape (rows, cols).
inline void matrix_in(nb::handle h, Eigen::Index rows, Eigen::Index cols, const char *what,
                      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> &out) {
  out.resize(rows, cols);
  copy_in(h, rows * cols, what, out);
}

// A new array of shape (n,) holding v.
inline nb::object vector_out(const Eigen::Ref<const Eigen::VectorXd> &v) {
  npy_intp dims[1] = {static_cast<npy_intp>(v.size())};
  PyObject *out = PyArray_SimpleNew(1, dims, NPY_DOUBLE);
  if (out == nullptr) throw nb::python_error();
  std::memcpy(PyArray_DATA(reinterpret_cast<PyArrayObject *>(out)), v.data(), sizeof(double) * v.size());
  return nb::steal(out);
}

// A new C-contiguous array of shape (rows, cols) holding M.
template <class M>
nb::object matrix_out(const M &m) {
  npy_intp dims[2] = {static_cast<npy_intp>(m.rows()), static_cast<npy_intp>(m.cols())};
  PyObject *out = PyArray_SimpleNew(2, dims, NPY_DOUBLE);
  if (out == nullptr) throw nb::python_error();
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> view(
      static_cast<double *>(PyArray_DATA(reinterpret_cast<PyArrayObject *>(out))), m.rows(), m.cols());
  view = m;
  return nb::steal(out);
}

}  // namespace extjac::arrays
