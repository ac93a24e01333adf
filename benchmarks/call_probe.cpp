// What a call from Python costs by itself: the same empty work behind a pybind11 method and
// behind a raw METH_FASTCALL builtin, in the three shapes of the README's stepping loop
// (no argument -> a tuple of two floats; three floats -> an int; an int -> None).
// Built and timed by benchmarks/call_probe.sh; docs/PERFORMANCE.md section 6.
#include <pybind11/pybind11.h>

namespace py = pybind11;

namespace {
struct Obj {
  double a = 1.0, b = 2.0;
};

PyObject* raw_noop(PyObject*, PyObject* const*, Py_ssize_t) { Py_RETURN_NONE; }
PyObject* raw_xp(PyObject*, PyObject* const*, Py_ssize_t) {
  PyObject* x = PyFloat_FromDouble(1.0);
  PyObject* y = PyFloat_FromDouble(2.0);
  PyObject* t = PyTuple_Pack(2, x, y);
  Py_DECREF(x);
  Py_DECREF(y);
  return t;
}
PyObject* raw_w3(PyObject*, PyObject* const* a, Py_ssize_t n) {
  if (n != 3) {
    PyErr_SetString(PyExc_TypeError, "w3() takes 3 arguments");
    return nullptr;
  }
  const double x = PyFloat_AsDouble(a[0]), y = PyFloat_AsDouble(a[1]), z = PyFloat_AsDouble(a[2]);
  if (PyErr_Occurred()) return nullptr;
  return PyLong_FromLong(x + y + z > 0 ? 1 : 0);
}
PyObject* raw_take_int(PyObject*, PyObject* const* a, Py_ssize_t n) {
  if (n != 1) {
    PyErr_SetString(PyExc_TypeError, "take_int() takes 1 argument");
    return nullptr;
  }
  if (PyLong_AsLong(a[0]) == -1 && PyErr_Occurred()) return nullptr;
  Py_RETURN_NONE;
}

template <auto F> PyCFunction fast() { return reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(F)); }
PyMethodDef raw_defs[] = {{"noop", fast<&raw_noop>(), METH_FASTCALL, nullptr},
                          {"xp", fast<&raw_xp>(), METH_FASTCALL, nullptr},
                          {"w3", fast<&raw_w3>(), METH_FASTCALL, nullptr},
                          {"take_int", fast<&raw_take_int>(), METH_FASTCALL, nullptr},
                          {nullptr, nullptr, 0, nullptr}};
}  // namespace

PYBIND11_MODULE(call_probe, m) {
  py::class_<Obj>(m, "Pybind")
      .def(py::init<>())
      .def("noop", [](Obj&) {})
      .def("xp", [](Obj& o) { return py::make_tuple(o.a, o.b); })
      .def("w3", [](Obj&, double x, double y, double z) { return x + y + z > 0 ? 1 : 0; })
      .def("take_int", [](Obj&, int) {});
  py::object raw = py::module_::import("types").attr("SimpleNamespace")();
  for (PyMethodDef* d = raw_defs; d->ml_name != nullptr; ++d)
    raw.attr(d->ml_name) = py::reinterpret_steal<py::object>(PyCFunction_NewEx(d, nullptr, nullptr));
  m.attr("raw") = raw;
}
