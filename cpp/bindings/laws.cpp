// The control laws of controller/laws.hpp, model (1) and the names of Law and OffReason, for
// Python. The laws are vectorised (py::vectorize): the state arguments broadcast like numpy
// arrays, so that clutchctl.stability evaluates the very C++ laws on whole grids of states;
// numbers in give a number (or a BacksteppingZ) out. backstepping_z of arrays is a structured
// array with the fields z1, z2, z3, G, phi2, which V1, phi2_dot and a_of_z take in place of a
// BacksteppingZ. The plant's rates and valve flows over arrays are clutchctl.model's.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <initializer_list>
#include <stdexcept>

#include "controller/controller.hpp"
#include "plant/plant.hpp"

namespace py = pybind11;
using namespace clutchctl;

namespace {

// A law of the coordinates for one BacksteppingZ and, as an overload, vectorised over
// backstepping_z's structured arrays. The scalar one comes first, so that a BacksteppingZ object
// is never offered to numpy. (The model and gains are taken by value throughout: py::vectorize
// cannot pass a const reference through.)
template <typename F, typename... Extra>
void def_scalar_and_vectorised(py::module_& m, const char* name, F f, const Extra&... extra) {
  m.def(name, f, extra...);
  m.def(name, py::vectorize(f), extra...);
}

using Flat = py::array_t<double, py::array::c_style | py::array::forcecast>;

// Length of equal 1-D arrays (clutchctl.model broadcasts and flattens before calling).
py::ssize_t common_length(std::initializer_list<const Flat*> arrays) {
  const py::ssize_t n = (*arrays.begin())->size();
  for (const Flat* a : arrays)
    if (a->ndim() != 1 || a->size() != n) throw std::invalid_argument("arrays must be 1-D of equal length");
  return n;
}

// Model (1) with the plant's own valve flow, for clutchctl.model: Plant::flows and derivative,
// the very functions the simulator's RK4 evaluates, over arrays of states and valve openings
// (an opening scales its valve's flow; 1 and 0 give exactly the plant's open and closed valve).
template <class Out> void store(Out& o, py::ssize_t i, const State& d) {
  o(0, i) = d(0);
  o(1, i) = d(1);
  o(2, i) = d(2);
}

}  // namespace

// After register_runtime (module.cpp): the signatures name the Plant class.
void register_model(py::module_& m) {
  m.def("plant_rates",
        [](const Plant& plant, const Flat& x1, const Flat& x2, const Flat& x3, const Flat& u1, const Flat& u2) {
          const py::ssize_t n = common_length({&x1, &x2, &x3, &u1, &u2});
          py::array_t<double> out({py::ssize_t(3), n});
          auto o = out.mutable_unchecked<2>();
          const double *a = x1.data(), *b = x2.data(), *c = x3.data(), *s = u1.data(), *e = u2.data();
          for (py::ssize_t i = 0; i < n; ++i) {
            const State x(a[i], b[i], c[i]);
            double in = 0.0, outflow = 0.0;
            plant.flows(x, true, true, in, outflow);
            store(o, i, derivative(plant.params().model, x, s[i] * in - e[i] * outflow));
          }
          return out;
        },
        py::arg("plant"), py::arg("x1"), py::arg("x2"), py::arg("x3"), py::arg("u1"), py::arg("u2"),
        "(3, n) array of (x1', x2', x3') [m/s, m/s^2, W] at states x1 [m], x2 [m/s], x3 [J] with "
        "supply / exhaust openings u1, u2 (1 open, 0 closed): model (1) with the plant's valve flow");
  m.def("mass_flow_rates",
        [](const ActuatorModel& md, const Flat& x1, const Flat& x2, const Flat& x3, const Flat& mdot) {
          const py::ssize_t n = common_length({&x1, &x2, &x3, &mdot});
          py::array_t<double> out({py::ssize_t(3), n});
          auto o = out.mutable_unchecked<2>();
          for (py::ssize_t i = 0; i < n; ++i) {
            store(o, i, derivative(md, State(x1.data()[i], x2.data()[i], x3.data()[i]), mdot.data()[i]));
          }
          return out;
        },
        py::arg("model"), py::arg("x1"), py::arg("x2"), py::arg("x3"), py::arg("mdot"),
        "(3, n) array of (x1', x2', x3') for net mass flows mdot [kg/s] into the chamber: model (1)");
  m.def("valve_flows",
        [](const Plant& plant, const Flat& x1, const Flat& x3, const Flat& u1, const Flat& u2) {
          const py::ssize_t n = common_length({&x1, &x3, &u1, &u2});
          py::array_t<double> out({py::ssize_t(2), n});
          auto o = out.mutable_unchecked<2>();
          for (py::ssize_t i = 0; i < n; ++i) {
            double in = 0.0, outflow = 0.0;
            plant.flows(State(x1.data()[i], 0.0, x3.data()[i]), true, true, in, outflow);
            o(0, i) = u1.data()[i] * in;
            o(1, i) = u2.data()[i] * outflow;
          }
          return out;
        },
        py::arg("plant"), py::arg("x1"), py::arg("x3"), py::arg("u1"), py::arg("u2"),
        "(2, n) array: mass flow [kg/s] through the supply valve into the chamber and through the "
        "exhaust valve out of it, at x1 [m], x3 [J] with openings u1, u2 (Plant::flows, the "
        "supply pressure plant.supply_pressure)");
}

void register_laws(py::module_& m) {
  PYBIND11_NUMPY_DTYPE(BacksteppingZ, z1, z2, z3, G, phi2);
  py::class_<BacksteppingZ>(m, "BacksteppingZ")
      .def_readonly("z1", &BacksteppingZ::z1)
      .def_readonly("z2", &BacksteppingZ::z2)
      .def_readonly("z3", &BacksteppingZ::z3)
      .def_readonly("G", &BacksteppingZ::G)
      .def_readonly("phi2", &BacksteppingZ::phi2);
  m.def("backstepping_z",
        py::vectorize([](ActuatorModel md, Gains g, double x1, double x2, double x3,
                         double x1_ref) { return backstepping_z(md, g, x1, x2, x3, x1_ref); }),
        py::arg("model"), py::arg("gains"), py::arg("x1"), py::arg("x2"), py::arg("x3"),
        py::arg("x1_ref"), "eqs (23), (27), (35)");

  def_scalar_and_vectorised(m, "phi2_dot",
                            [](ActuatorModel md, Gains g, double x1, const BacksteppingZ& z) {
                              return phi2_dot(md, g, x1, z);
                            },
                            py::arg("model"), py::arg("gains"), py::arg("x1"), py::arg("z"),
                            "d phi2 / dt along model (1), eq (36)");
  def_scalar_and_vectorised(m, "a_of_z",
                            [](ActuatorModel md, Gains g, double x1, const BacksteppingZ& z) {
                              return a_of_z(md, g, x1, z);
                            },
                            py::arg("model"), py::arg("gains"), py::arg("x1"), py::arg("z"), "eq (10)");
  def_scalar_and_vectorised(m, "V1", [](Gains g, const BacksteppingZ& z) { return V1(g, z); },
                            py::arg("gains"), py::arg("z"), "eq (4)");

  m.def("s_of",
        py::vectorize([](ActuatorModel md, Gains g, double x1, double x3, double x1_ref) {
          return s_of(md, g, x1, x3, x1_ref);
        }),
        py::arg("model"), py::arg("gains"), py::arg("x1"), py::arg("x3"), py::arg("x1_ref"), "eq (17)");
  m.def("V2",
        py::vectorize([](ActuatorModel md, Gains g, double x1, double x2, double x3,
                         double x1_ref) { return V2(md, g, x1, x2, x3, x1_ref); }),
        py::arg("model"), py::arg("gains"), py::arg("x1"), py::arg("x2"), py::arg("x3"),
        py::arg("x1_ref"), "eq (14)");
  m.def("derivative",
        [](const ActuatorModel& md, double x1, double x2, double x3, double mdot) {
          const State d = derivative(md, State(x1, x2, x3), mdot);
          return py::make_tuple(d(0), d(1), d(2));
        },
        py::arg("model"), py::arg("x1"), py::arg("x2"), py::arg("x3"), py::arg("mdot"),
        "model (1): (x1', x2', x3') for net mass flow mdot [kg/s] into the chamber");

  // The C++ names (clutchd's logs use them too): one vocabulary for Python and C++.
  m.def("to_string", [](Law l) { return to_string(l); }, py::arg("law"), "'off', 'local' or 'global'");
  m.def("to_string", [](OffReason r) { return to_string(r); }, py::arg("reason"),
        "'none', 'dead_band', ...: why a tick gave no command from a law");
}
