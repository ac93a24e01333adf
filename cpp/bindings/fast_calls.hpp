// Raw CPython entry points (METH_FASTCALL) for the calls of a loop stepped from Python:
// Controller.step_w, Plant.measure_xp, Plant.step_w and loop_period. Why: pybind11's dispatcher
// (function record, overload loop, argument loaders, the result cast) costs ~100-130 ns per call
// against ~25 ns for a METH_FASTCALL builtin (measured with a no-op of each: docs/PERFORMANCE.md
// section 6), and the README's loop makes three calls per tick. Only the entry differs: the same
// C++ calls, pybind11's own casters for the arguments (so ints, floats, numpy scalars and NaN are
// taken exactly as before), the same exceptions (TypeError for a wrong type, ValueError for a bad
// w). The methods are method descriptors of the pybind11 classes, so CPython checks the type of
// self before the call; the C++ object is pybind11's value pointer of that instance.
#pragma once

#include <pybind11/pybind11.h>

#include <exception>
#include <new>
#include <typeinfo>

#include "controller/controller.hpp"
#include "plant/plant.hpp"
#include "sim/closed_loop.hpp"

namespace clutchctl::bindings {

namespace fast {

namespace py = pybind11;

// The pybind11 type records, looked up once at registration.
inline const py::detail::type_info* controller_type = nullptr;
inline const py::detail::type_info* plant_type = nullptr;

// The C++ object of a pybind11 instance of (a subclass of) the bound type, or nullptr with a
// TypeError set: not such an instance, or one whose __init__ has not run.
template <class T>
T* cpp_object(PyObject* obj, const py::detail::type_info* ti, const char* fn, const char* what) {
  if (obj != nullptr && PyObject_TypeCheck(obj, ti->type)) {
    auto* inst = reinterpret_cast<py::detail::instance*>(obj);
    const py::detail::value_and_holder vh = inst->get_value_and_holder(ti, false);
    // As pybind11's own caster: the value pointer decides (null until __init__ ran; set without a
    // holder for an instance that refers to a C++ object owned elsewhere).
    if (vh.inst != nullptr && vh.value_ptr() != nullptr) return vh.template value_ptr<T>();
  }
  PyErr_Format(PyExc_TypeError, "%s(): %s must be an initialised %s, got %s", fn, what, ti->type->tp_name,
               obj == nullptr ? "nothing" : Py_TYPE(obj)->tp_name);
  return nullptr;
}

// Positional and keyword arguments by name, as pybind11's py::arg did: each given exactly once.
template <std::size_t N>
bool collect(const char* fn, const char* const (&names)[N], PyObject* const* args, Py_ssize_t nargs,
             PyObject* kwnames, PyObject* (&out)[N]) {
  if (nargs > static_cast<Py_ssize_t>(N)) {
    PyErr_Format(PyExc_TypeError, "%s() takes %d arguments (%zd given)", fn, static_cast<int>(N), nargs);
    return false;
  }
  for (std::size_t i = 0; i < N; ++i) out[i] = i < static_cast<std::size_t>(nargs) ? args[i] : nullptr;
  const Py_ssize_t nkw = kwnames == nullptr ? 0 : PyTuple_GET_SIZE(kwnames);
  for (Py_ssize_t k = 0; k < nkw; ++k) {
    PyObject* key = PyTuple_GET_ITEM(kwnames, k);
    std::size_t i = 0;
    while (i < N && PyUnicode_CompareWithASCIIString(key, names[i]) != 0) ++i;
    if (i == N || out[i] != nullptr) {
      PyErr_Format(PyExc_TypeError, "%s(): %s keyword argument '%U'", fn, i == N ? "unexpected" : "repeated", key);
      return false;
    }
    out[i] = args[nargs + k];
  }
  for (std::size_t i = 0; i < N; ++i)
    if (out[i] == nullptr) {
      PyErr_Format(PyExc_TypeError, "%s(): missing argument '%s'", fn, names[i]);
      return false;
    }
  return true;
}

// pybind11's caster with conversion, as its dispatcher's second pass (the only overload) uses it.
template <class T> bool load(PyObject* o, T& v, const char* fn, const char* name, const char* type) {
  py::detail::make_caster<T> c;
  if (c.load(o, true)) {
    v = py::detail::cast_op<T>(c);
    return true;
  }
  PyErr_Format(PyExc_TypeError, "%s(): incompatible function arguments: %s must be %s, got %s", fn, name,
               type, Py_TYPE(o)->tp_name);
  return false;
}

inline PyObject* controller_step_w(PyObject* self, PyObject* const* args, Py_ssize_t nargs,
                                   PyObject* kwnames) {
  static constexpr const char* names[] = {"x1", "p", "x1_ref"};
  PyObject* a[3];
  Controller* c = cpp_object<Controller>(self, controller_type, "step_w", "self");
  if (c == nullptr || !collect("step_w", names, args, nargs, kwnames, a)) return nullptr;
  ControllerInput in;
  if (!load(a[0], in.x1, "step_w", "x1", "float") || !load(a[1], in.p, "step_w", "p", "float") ||
      !load(a[2], in.x1_ref, "step_w", "x1_ref", "float"))
    return nullptr;
  return PyLong_FromLong(c->step(in).cmd.w());
}

inline PyObject* plant_measure_xp(PyObject* self, PyObject* const*, Py_ssize_t nargs) {
  Plant* p = cpp_object<Plant>(self, plant_type, "measure_xp", "self");
  if (p == nullptr) return nullptr;
  if (nargs != 0) {
    PyErr_SetString(PyExc_TypeError, "measure_xp() takes no arguments");
    return nullptr;
  }
  const Measurement y = p->measure();
  PyObject* x1 = PyFloat_FromDouble(y.x1);
  PyObject* pr = x1 == nullptr ? nullptr : PyFloat_FromDouble(y.p);
  PyObject* t = pr == nullptr ? nullptr : PyTuple_Pack(2, x1, pr);
  Py_XDECREF(x1);
  Py_XDECREF(pr);
  return t;
}

inline bool valve_w(PyObject* o, int& w, const char* fn) {
  if (!load(o, w, fn, "w", "int")) return false;
  if (w >= -1 && w <= 1) return true;
  PyErr_SetString(PyExc_ValueError, "valve input w must be +1 (supply), 0 (closed) or -1 (exhaust)");
  return false;
}

inline PyObject* plant_step_w(PyObject* self, PyObject* const* args, Py_ssize_t nargs, PyObject* kwnames) {
  static constexpr const char* names[] = {"w"};
  PyObject* a[1];
  Plant* p = cpp_object<Plant>(self, plant_type, "step_w", "self");
  int w = 0;
  if (p == nullptr || !collect("step_w", names, args, nargs, kwnames, a) || !valve_w(a[0], w, "step_w"))
    return nullptr;
  p->step(ValveCommand{w > 0, w < 0});
  Py_RETURN_NONE;
}

inline PyObject* loop_period_call(PyObject*, PyObject* const* args, Py_ssize_t nargs, PyObject* kwnames) {
  static constexpr const char* names[] = {"controller", "plant", "x1_ref"};
  PyObject* a[3];
  if (!collect("loop_period", names, args, nargs, kwnames, a)) return nullptr;
  Controller* c = cpp_object<Controller>(a[0], controller_type, "loop_period", "controller");
  Plant* plant = c == nullptr ? nullptr : cpp_object<Plant>(a[1], plant_type, "loop_period", "plant");
  double ref = 0.0;
  if (plant == nullptr || !load(a[2], ref, "loop_period", "x1_ref", "float")) return nullptr;
  Measurement y;
  const ControllerOutput o = loop_period(*c, *plant, ref, false, y);
  plant->step(o.cmd);
  return PyLong_FromLong(o.cmd.w());
}

// The entry as CPython calls it: no C++ exception may cross into CPython's C frames. The calls
// above are noexcept, but pybind11's type lookup for a Python subclass fills a cache on its first
// use and may throw (error_already_set, bad_alloc).
template <auto F, class... Args>
PyObject* guarded(PyObject* self, Args... args) noexcept {
  try {
    return F(self, args...);
  } catch (py::error_already_set& e) {
    e.restore();
  } catch (const std::bad_alloc&) {
    PyErr_NoMemory();
  } catch (const std::exception& e) {
    PyErr_SetString(PyExc_RuntimeError, e.what());
  } catch (...) {
    PyErr_SetString(PyExc_RuntimeError, "unknown C++ exception");
  }
  return nullptr;
}

}  // namespace fast

}  // namespace clutchctl::bindings
