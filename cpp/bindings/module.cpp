// The thin pybind11 layer: definitions, argument names and docstrings only. The friendly API is
// pure Python in python/harness/clutchctl.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <initializer_list>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "bindings/fast_calls.hpp"
#include "bindings/fields.hpp"
#include "controller/controller.hpp"
#include "plant/plant.hpp"
#include "sim/closed_loop.hpp"
#include "sim/open_loop.hpp"
#include "sim/table_metrics.hpp"

namespace py = pybind11;
using namespace clutchctl;
using bindings::def_params;

namespace {

void register_params(py::module_& m) {
  def_params<ActuatorModel>(m, "ActuatorModel", "Parameters of model (1), SI units.")
      .def("V", &ActuatorModel::V, py::arg("x1"), "chamber volume [m^3] at x1 [m]")
      .def("fl", &ActuatorModel::fl, py::arg("x1"), "clutch load [N] at x1 [m]")
      .def("dfl", &ActuatorModel::dfl, py::arg("x1"), "d fl / d x1 [N/m]")
      .def("x3_star", &ActuatorModel::x3_star, py::arg("x1_ref"), "equilibrium x3* [J], eq (2)")
      .def("f", &ActuatorModel::f, py::arg("x1"), py::arg("x3"), "f(x1, x3) of eq (14) [m/s^2]");

  def_params<Gains>(m, "Gains", "Tuning of controllers I and II (Appendix A).");

  def_params<ValveTimingParams>(m, "ValveTimingParams", "Valve timing limits [s].");

  // The members and every spelling from the one table of names (controller/controller.hpp).
  py::enum_<ControllerType> type(m, "ControllerType");
  for (const ControllerTypeName& n : kControllerTypeNames) {
    std::string upper = n.word;
    for (char& c : upper) c = char(std::toupper(static_cast<unsigned char>(c)));
    type.value(upper.c_str(), n.type);
  }
  m.def("controller_type_names", [] {
    py::list out;
    for (const ControllerTypeName& n : kControllerTypeNames) out.append(py::make_tuple(n.paper, n.word, n.type));
    return out;
  }, "(paper numeral, word, ControllerType) of every controller: the names clutchd, the C API and "
     "clutchctl.params accept");
  py::enum_<Law>(m, "Law").value("OFF", Law::Off).value("LOCAL", Law::Local).value("GLOBAL", Law::Global);
  py::enum_<OffReason>(m, "OffReason")
      .value("NONE", OffReason::None)
      .value("DEAD_BAND", OffReason::DeadBand)
      .value("NEAR_ZERO", OffReason::NearZero)
      .value("BAD_REFERENCE", OffReason::BadReference)
      .value("BAD_POSITION", OffReason::BadPosition)
      .value("BAD_PRESSURE", OffReason::BadPressure)
      .value("BAD_VELOCITY", OffReason::BadVelocity)
      .value("SETTLING", OffReason::Settling)
      .value("HOLDING", OffReason::Holding);
  py::enum_<RobustMode>(m, "RobustMode", "Controller IV's mode")
      .value("SETTLE", RobustMode::Settle)
      .value("MOVE", RobustMode::Move)
      .value("PULSE", RobustMode::Pulse)
      .value("HOLD", RobustMode::Hold)
      .value("RELEASE", RobustMode::Release);

  py::class_<LoadEstimate>(m, "LoadEstimate", "Controller IV's load estimate and its confidence, SI units.")
      .def(py::init([](double Kl, double Ml, double Ll, double Fc, double p_std, int updates) {
             return LoadEstimate{Kl, Ml, Ll, Fc, p_std, updates};
           }),
           py::arg("Kl") = 0.0, py::arg("Ml") = 0.0, py::arg("Ll") = 0.0, py::arg("Fc") = 0.0,
           py::arg("p_std") = 0.0, py::arg("updates") = 0)
      .def_readwrite("Kl", &LoadEstimate::Kl, "[N]")
      .def_readwrite("Ml", &LoadEstimate::Ml, "[N/m]")
      .def_readwrite("Ll", &LoadEstimate::Ll, "[1/m]")
      .def_readwrite("Fc", &LoadEstimate::Fc, "Coulomb friction [N]")
      .def_readwrite("p_std", &LoadEstimate::p_std, "std of the equilibrium pressure at the reference [Pa]")
      .def_readwrite("updates", &LoadEstimate::updates, "rest points used")
      .def("__repr__", [](const LoadEstimate& L) {
        char b[160];
        std::snprintf(b, sizeof b, "LoadEstimate(Kl=%g, Ml=%g, Ll=%g, Fc=%g, p_std=%g, updates=%d)", L.Kl,
                      L.Ml, L.Ll, L.Fc, L.p_std, L.updates);
        return std::string(b);
      });

  def_params<ValveBelief>(m, "ValveBelief", "Controller IV's valve model (a datasheet), SI units.");

  def_params<RobustParams>(m, "RobustParams", "Controller IV configuration, SI units.");

  def_params<PidParams>(m, "PidParams", "Baseline PWM-PID configuration, SI units.");

  def_params<SmcParams>(m, "SmcParams", "Baseline sliding-mode configuration, SI units.");

  py::enum_<FlowModel>(m, "FlowModel").value("IDEAL", FlowModel::Ideal).value("ORIFICE", FlowModel::Orifice);

  def_params<ControllerParams>(m, "ControllerParams", "Controller configuration, SI units.");

  def_params<PlantParams>(m, "PlantParams", "Simulated actuator configuration, SI units.");

  m.def("valveset_model", &valveset_model, py::arg("valveset"));
  m.def("valveset_controller", &valveset_controller, py::arg("valveset"),
        py::arg("type") = ControllerType::Combined);
  m.def("valveset_plant", &valveset_plant, py::arg("valveset"), py::arg("realistic") = false);
  const ActuatorModel air;
  m.def("mass_flow_from_lps", &mass_flow_from_lps, py::arg("q_lps"), py::arg("R") = air.R,
        py::arg("T0") = air.T0, "mass flow [kg/s] of a standard volumetric flow [l/s]");
  m.def("rated_umax", &rated_umax, py::arg("model"),
        "the paper's Umax [kg/s]: the valves' rated VALVE_FLOW_LPS as mass flow of the model's air");
  m.attr("VALVE_FLOW_LPS") = kValveFlowLps;
  m.attr("EXHAUST_VALVE_FLOW_LPS") = kExhaustValveFlowLps;
  m.attr("FILTER_POLE") = kFilterPole;
  m.attr("VALVESET2_MIN_OPEN_INTERVAL") = kValveset2MinOpenInterval;
}

// A numpy array that takes over the vector's buffer: the capsule frees it with the array, so the
// log is never copied.
template <class T> py::array_t<T> owning_array(std::vector<T>&& v) {
  auto* held = new std::vector<T>(std::move(v));
  py::capsule owner(held, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(static_cast<py::ssize_t>(held->size()), held->data(), owner);
}

// The kept columns of a log (the others are empty and left out), moved into numpy arrays.
py::dict log_dict(RunLog& log, const ClosedLoop& loop) {
  py::dict out;
  const std::vector<std::string>& kept = loop.logged();
  auto add = [&](const char* name, auto& c) {
    if (std::find(kept.begin(), kept.end(), name) != kept.end()) out[name] = owning_array(std::move(c));
  };
  log.for_each_double(add);
  log.for_each_int(add);
  return out;
}

LogOptions log_options(const std::optional<std::vector<std::string>>& signals, std::size_t every) {
  LogOptions lo;
  lo.every = every;
  if (signals) {
    if (signals->empty()) throw std::invalid_argument("signals: name at least one signal (or None for all)");
    lo.signals = *signals;
  }
  return lo;
}

std::vector<double> reference_copy(const py::array_t<double, py::array::c_style | py::array::forcecast>& ref) {
  if (ref.ndim() != 1) throw std::invalid_argument("reference must be one-dimensional");
  return std::vector<double>(ref.data(), ref.data() + ref.shape(0));
}

// A plant change schedule from Python's [(t [s], PlantChange), ...] (validated by the plant).
using ChangeList = std::vector<std::pair<double, PlantChange>>;
ChangeSchedule change_schedule(const ChangeList& knots) {
  ChangeSchedule s;
  for (const auto& [t, c] : knots)
    if (!s.add(t, c))
      throw std::invalid_argument("change schedule: at most " + std::to_string(ChangeSchedule::kMaxKnots) + " knots");
  return s;
}
RunOptions run_options(bool full_state, const ChangeList& changes) {
  RunOptions o;
  o.full_state = full_state;
  o.changes = change_schedule(changes);
  return o;
}

// The batch table's metrics (sim/table_metrics.hpp) as the dict clutchctl.batch.run_metrics gives.
py::dict metrics_dict(const TableMetrics& t) {
  py::dict d;
  d["t_02_max"] = t.t_02_max; d["t_04_max"] = t.t_04_max; d["t_02_mean"] = t.t_02_mean;
  d["unsettled"] = t.unsettled; d["end_error_mm_max"] = t.end_error_mm_max;
  d["end_error_mm_mean"] = t.end_error_mm_mean; d["engage_steps"] = t.engage_steps;
  d["engage_met"] = t.engage_met; d["engage_t_02_max"] = t.engage_t_02_max;
  d["engage_end_error_mm_max"] = t.engage_end_error_mm_max; d["max_overshoot_mm"] = t.max_overshoot_mm;
  d["openings_supply"] = t.openings_supply; d["openings_exhaust"] = t.openings_exhaust;
  d["air_supplied_g"] = t.air_supplied_g; d["air_exhausted_g"] = t.air_exhausted_g;
  return d;
}

void register_table_metrics(py::module_& m) {
  py::class_<MetricBands>(m, "MetricBands",
                          "The definitions the batch table's metrics use, SI (clutchctl.metrics holds the values).")
      .def(py::init<>())
      .def_readwrite("fine", &MetricBands::fine, "[m] the t_02 band")
      .def_readwrite("coarse", &MetricBands::coarse, "[m] the t_04 band")
      .def_readwrite("end_window", &MetricBands::end_window, "[s] window of the steady-state error")
      .def_readwrite("reach_time", &MetricBands::reach_time, "[s] requirement: reach time after the ramp")
      .def_readwrite("steady_error", &MetricBands::steady_error, "[m] requirement: steady-state error below")
      .def_readwrite("engage_lo", &MetricBands::engage_lo, "[m] engage area, lower end (inclusive)")
      .def_readwrite("engage_hi", &MetricBands::engage_hi, "[m] engage area, upper end (inclusive)")
      .def_readwrite("period", &MetricBands::period, "[s] sample period");

  using F64 = py::array_t<double, py::array::c_style | py::array::forcecast>;
  using I8 = py::array_t<std::int8_t, py::array::c_style | py::array::forcecast>;
  m.def("table_metrics",
        [](F64 ref, F64 x1, I8 supply_cmd, I8 exhaust_cmd, F64 air_in, F64 air_out, const MetricBands& bands) {
          const py::ssize_t n = ref.ndim() == 1 ? ref.shape(0) : -1;
          for (const py::array* a : std::initializer_list<const py::array*>{&x1, &supply_cmd, &exhaust_cmd, &air_in, &air_out})
            if (n < 1 || a->ndim() != 1 || a->shape(0) != n)
              throw std::invalid_argument("table_metrics: six 1-D arrays of the same non-zero length");
          return metrics_dict(table_metrics(ref.data(), x1.data(), supply_cmd.data(), exhaust_cmd.data(),
                                            air_in.data(), air_out.data(), static_cast<std::size_t>(n), bands));
        },
        py::arg("ref"), py::arg("x1"), py::arg("supply_cmd"), py::arg("exhaust_cmd"), py::arg("air_in"),
        py::arg("air_out"), py::arg("bands"),
        "The batch table's metrics of a run's samples (clutchctl.batch.run_metrics, bit for bit); a dict.");
  m.def("run_table_metrics",
        [](const ControllerParams& cp, const PlantParams& pp, F64 ref, bool full_state, const MetricBands& bands,
           const ChangeList& changes) {
          LogOptions lo;
          lo.signals = {"x1", "supply_cmd", "exhaust_cmd", "air_in", "air_out"};
          ClosedLoop loop(cp, pp, run_options(full_state, changes), lo);
          const std::vector<double> r = reference_copy(ref);
          if (r.empty()) throw std::invalid_argument("reference must not be empty");
          TableMetrics t;
          {
            py::gil_scoped_release release;
            const RunLog L = loop.run(r.data(), r.size());
            t = table_metrics(r.data(), L.x1.data(), L.supply_cmd.data(), L.exhaust_cmd.data(), L.air_in.data(),
                              L.air_out.data(), r.size(), bands);
          }
          return metrics_dict(t);
        },
        py::arg("controller"), py::arg("plant"), py::arg("reference"), py::arg("full_state"), py::arg("bands"),
        py::arg("changes") = ChangeList{},
        "A closed-loop run logging only what the batch metrics read, and its metrics (table_metrics); a dict.");
}

// The lean path for loops stepped from Python (bindings/fast_calls.hpp says why): raw METH_FASTCALL
// methods on the pybind11 classes, docstrings in pybind11's form so the stubs read them alike.
PyMethodDef kControllerFast[] = {
    {"step_w", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(&bindings::fast::guarded<&bindings::fast::controller_step_w, PyObject* const*, Py_ssize_t, PyObject*>)),
     METH_FASTCALL | METH_KEYWORDS,
     "step_w(self: clutchctl._core.Controller, x1: typing.SupportsFloat | typing.SupportsIndex, p: "
     "typing.SupportsFloat | typing.SupportsIndex, x1_ref: typing.SupportsFloat | typing.SupportsIndex) -> int\n\n"
     "step without x2, returning only w: +1 supply, 0 closed, -1 exhaust (the same tick as step; the full "
     "ControllerOutput stays with step)"},
    {nullptr, nullptr, 0, nullptr}};
PyMethodDef kPlantFast[] = {
    {"measure_xp", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(&bindings::fast::guarded<&bindings::fast::plant_measure_xp, PyObject* const*, Py_ssize_t>)),
     METH_FASTCALL,
     "measure_xp(self: clutchctl._core.Plant) -> tuple[float, float]\n\n"
     "measure as a tuple (x1 [m], p [Pa abs]), no Measurement object"},
    {"step_w", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(&bindings::fast::guarded<&bindings::fast::plant_step_w, PyObject* const*, Py_ssize_t, PyObject*>)),
     METH_FASTCALL | METH_KEYWORDS,
     "step_w(self: clutchctl._core.Plant, w: typing.SupportsInt | typing.SupportsIndex) -> None\n\n"
     "step holding w: +1 supply, 0 closed, -1 exhaust"},
    {nullptr, nullptr, 0, nullptr}};
PyMethodDef kLoopPeriod = {
    "loop_period", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(&bindings::fast::guarded<&bindings::fast::loop_period_call, PyObject* const*, Py_ssize_t, PyObject*>)),
    METH_FASTCALL | METH_KEYWORDS,
    "loop_period(controller: clutchctl._core.Controller, plant: clutchctl._core.Plant, x1_ref: "
    "typing.SupportsFloat | typing.SupportsIndex) -> int\n\n"
    "one period in one call: measure, controller tick, plant period; returns w"};

void add_methods(const py::object& cls, PyMethodDef* defs) {
  for (PyMethodDef* d = defs; d->ml_name != nullptr; ++d) {
    py::object descr = py::reinterpret_steal<py::object>(
        PyDescr_NewMethod(reinterpret_cast<PyTypeObject*>(cls.ptr()), d));
    if (!descr) throw py::error_already_set();
    py::setattr(cls, d->ml_name, descr);
  }
}

void register_fast_calls(py::module_& m) {
  bindings::fast::controller_type = py::detail::get_type_info(typeid(Controller));
  bindings::fast::plant_type = py::detail::get_type_info(typeid(Plant));
  add_methods(m.attr("Controller"), kControllerFast);
  add_methods(m.attr("Plant"), kPlantFast);
  py::object f = py::reinterpret_steal<py::object>(PyCFunction_NewEx(&kLoopPeriod, nullptr, m.attr("__name__").ptr()));
  if (!f) throw py::error_already_set();
  m.add_object("loop_period", f);
}

void register_runtime(py::module_& m) {
  py::class_<ValveCommand>(m, "ValveCommand")
      .def(py::init<>())
      .def(py::init([](bool s, bool e) { return ValveCommand{s, e}; }), py::arg("supply"), py::arg("exhaust"))
      .def_readwrite("supply", &ValveCommand::supply)
      .def_readwrite("exhaust", &ValveCommand::exhaust)
      .def_property_readonly("w", &ValveCommand::w, "+1 supply, 0 closed, -1 exhaust")
      .def("__repr__", [](const ValveCommand& c) {
        return std::string("ValveCommand(supply=") + (c.supply ? "True" : "False") +
               ", exhaust=" + (c.exhaust ? "True" : "False") + ")";
      });

  py::class_<ControllerOutput>(m, "ControllerOutput")
      .def_readonly("cmd", &ControllerOutput::cmd)
      .def_readonly("law", &ControllerOutput::law)
      .def_readonly("reason", &ControllerOutput::reason)
      .def_readonly("timing_limited", &ControllerOutput::timing_limited)
      .def_readonly("w_law", &ControllerOutput::w_law)
      .def_readonly("x2_hat", &ControllerOutput::x2_hat, "[m/s]")
      .def_readonly("x3", &ControllerOutput::x3, "[J]")
      .def_readonly("x3_err", &ControllerOutput::x3_err, "[J]")
      .def_readonly("z1", &ControllerOutput::z1)
      .def_readonly("z2", &ControllerOutput::z2)
      .def_readonly("z3", &ControllerOutput::z3)
      .def_readonly("V1", &ControllerOutput::V1)
      .def_readonly("V2", &ControllerOutput::V2)
      .def_readonly("s", &ControllerOutput::s)
      .def_readonly("mode", &ControllerOutput::mode, "controller IV's mode")
      .def_readonly("Kl_hat", &ControllerOutput::Kl_hat, "IV's load estimate [N]")
      .def_readonly("Ml_hat", &ControllerOutput::Ml_hat, "[N/m]")
      .def_readonly("Ll_hat", &ControllerOutput::Ll_hat, "[1/m]")
      .def_readonly("Fc_hat", &ControllerOutput::Fc_hat, "IV's Coulomb friction estimate [N]")
      .def_readonly("p_eq_std", &ControllerOutput::p_eq_std, "std of the equilibrium pressure at the reference [Pa]")
      .def_readonly("valve_gain_supply", &ControllerOutput::valve_gain_supply)
      .def_readonly("valve_gain_exhaust", &ControllerOutput::valve_gain_exhaust)
      .def_readonly("load_updates", &ControllerOutput::load_updates)
      .def("__repr__", &bindings::properties_repr);

  py::class_<Controller>(m, "Controller")
      .def(py::init<const ControllerParams&>(), py::arg("params"))
      .def("step",
           [](Controller& c, double x1, double p, double x1_ref, py::object x2) {
             ControllerInput in;
             in.x1 = x1;
             in.p = p;
             in.x1_ref = x1_ref;
             if (!x2.is_none()) {
               in.has_x2 = true;
               in.x2 = x2.cast<double>();
             }
             return c.step(in);
           },
           py::arg("x1"), py::arg("p"), py::arg("x1_ref"), py::arg("x2") = py::none(),
           "One 1 ms tick from measured x1 [m], p [Pa abs], reference [m], optional x2 [m/s].")
      .def("reset", &Controller::reset)
      .def_property_readonly("params", &Controller::params)
      .def("load_estimate", &Controller::load_estimate, py::arg("x1_ref") = 0.0,
           "controller IV's load estimate (p_std at x1_ref [m])")
      .def("set_load_estimate", &Controller::set_load_estimate, py::arg("estimate"),
           "start controller IV from a saved estimate: clamped into load_range, covariance kept");
  m.def("load_range", [](const ActuatorModel& am, const RobustParams& rp) {
        const LoadRange r = load_range(am, rp);
        return py::make_tuple(r.lo, r.hi);
      }, py::arg("model"), py::arg("robust"),
      "(lo, hi): the LoadEstimate ranges controller IV projects its estimate onto");

  py::class_<Measurement>(m, "Measurement")
      .def_readonly("x1", &Measurement::x1, "[m]")
      .def_readonly("p", &Measurement::p, "[Pa]")
      .def("__repr__", &bindings::properties_repr);

  py::class_<PlantChange>(m, "PlantChange",
                          "The plant's parameters at one time of a change schedule, relative to its own: "
                          "factors on Kl, Ml, Ll, on both valves' rated flows and on both closing delays, "
                          "and a ceiling on the supply pressure [Pa abs] (inf: none). Defaults: no change.")
      .def(py::init([](double Kl, double Ml, double Ll, double supply_capacity, double exhaust_capacity,
                       double close_delay, double supply_max) {
             return PlantChange{Kl, Ml, Ll, supply_capacity, exhaust_capacity, close_delay, supply_max};
           }),
           py::kw_only(), py::arg("Kl") = 1.0, py::arg("Ml") = 1.0, py::arg("Ll") = 1.0,
           py::arg("supply_capacity") = 1.0, py::arg("exhaust_capacity") = 1.0, py::arg("close_delay") = 1.0,
           py::arg("supply_max") = std::numeric_limits<double>::infinity())
      .def_readwrite("Kl", &PlantChange::Kl, "factor on the load's Kl")
      .def_readwrite("Ml", &PlantChange::Ml, "factor on the load's Ml")
      .def_readwrite("Ll", &PlantChange::Ll, "factor on the load's Ll")
      .def_readwrite("supply_capacity", &PlantChange::supply_capacity, "factor on the supply valve's rated flow")
      .def_readwrite("exhaust_capacity", &PlantChange::exhaust_capacity, "factor on the exhaust valve's rated flow")
      .def_readwrite("close_delay", &PlantChange::close_delay, "factor on both valves' closing delays")
      .def_readwrite("supply_max", &PlantChange::supply_max, "ceiling on the supply pressure [Pa abs] (inf: none)")
      .def("__repr__", [](const PlantChange& c) {
        char b[200];
        std::snprintf(b, sizeof b,
                      "PlantChange(Kl=%g, Ml=%g, Ll=%g, supply_capacity=%g, exhaust_capacity=%g, close_delay=%g, "
                      "supply_max=%g)",
                      c.Kl, c.Ml, c.Ll, c.supply_capacity, c.exhaust_capacity, c.close_delay, c.supply_max);
        return std::string(b);
      });

  m.def("change_at",
        [](const ChangeList& knots, double t) {
          std::size_t cursor = 0;
          return change_schedule(knots).at(t, cursor);
        },
        py::arg("changes"), py::arg("t"), "the PlantChange of a change schedule at time t [s]");

  py::class_<Plant>(m, "Plant")
      .def(py::init<const PlantParams&>(), py::arg("params"))
      .def("set_changes", [](Plant& p, const ChangeList& knots) { p.set_changes(change_schedule(knots)); },
           py::arg("changes"),
           "a plant that changes while it runs: [(t [s], PlantChange), ...] in increasing time, linear "
           "between knots, applied at the start of every period (plant/change_schedule.hpp); [] for none")
      .def_property_readonly("change", &Plant::change, "the PlantChange in force now")
      .def("reset", &Plant::reset)
      .def("set_state",
           [](Plant& p, double x1, double x2, double x3) {
             const ActuatorModel& m = p.params().model;
             if (!(std::isfinite(x1) && x1 >= 0.0 && x1 <= m.x1_max))
               throw std::invalid_argument("set_state: x1 must be in [0, x1_max] m");
             if (!std::isfinite(x2)) throw std::invalid_argument("set_state: x2 must be finite");
             if (!(std::isfinite(x3) && x3 > 0.0)) throw std::invalid_argument("set_state: x3 must be positive [J]");
             p.set_state(State(x1, x2, x3));
           },
           py::arg("x1"), py::arg("x2"), py::arg("x3"), "state now: x1 [m], x2 [m/s], x3 = p V [J]")
      .def("measure", &Plant::measure)
      .def("step", &Plant::step, py::arg("cmd"))
      .def_property_readonly("state", [](const Plant& p) {
        return py::make_tuple(p.state()(0), p.state()(1), p.state()(2));
      })
      .def_property_readonly("pressure", &Plant::pressure)
      .def_property_readonly("time", &Plant::time)
      .def_property_readonly("air_in", &Plant::air_in)
      .def_property_readonly("air_out", &Plant::air_out)
      .def_property_readonly("supply_open", &Plant::supply_open)
      .def_property_readonly("exhaust_open", &Plant::exhaust_open)
      .def_property_readonly("params", &Plant::params);

  register_fast_calls(m);

  py::class_<ClosedLoop>(m, "ClosedLoop",
                         "The closed loop kept alive between run() calls, for long runs in chunks.")
      .def(py::init([](const ControllerParams& cp, const PlantParams& pp, bool full_state,
                       std::optional<std::vector<std::string>> signals, std::size_t every, const ChangeList& changes) {
             return ClosedLoop(cp, pp, run_options(full_state, changes), log_options(signals, every));
           }),
           py::arg("controller"), py::arg("plant"), py::arg("full_state") = false,
           py::arg("signals") = py::none(), py::arg("every") = 1, py::arg("changes") = ChangeList{})
      .def("run",
           [](ClosedLoop& loop, py::array_t<double, py::array::c_style | py::array::forcecast> ref) {
             const std::vector<double> r = reference_copy(ref);
             RunLog log;
             {
               py::gil_scoped_release release;
               log = loop.run(r.data(), r.size());
             }
             return log_dict(log, loop);
           },
           py::arg("reference"),
           "the next len(reference) periods from where the last call stopped; a dict of numpy arrays")
      .def_property_readonly("ticks", &ClosedLoop::ticks, "periods run so far");

  m.def("run_open_loop",
        [](const PlantParams& pp, py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast> cmd,
           py::array_t<std::int64_t, py::array::c_style | py::array::forcecast> begin,
           py::array_t<std::int64_t, py::array::c_style | py::array::forcecast> end,
           py::array_t<double, py::array::c_style | py::array::forcecast> x1,
           py::array_t<double, py::array::c_style | py::array::forcecast> p) {
          if (cmd.ndim() != 1 || begin.ndim() != 1 || end.ndim() != 1 || x1.ndim() != 1 || p.ndim() != 1)
            throw std::invalid_argument("run_open_loop: every argument must be one-dimensional");
          const std::size_t n = std::size_t(cmd.shape(0)), ns = std::size_t(begin.shape(0));
          if (std::size_t(end.shape(0)) != ns || std::size_t(x1.shape(0)) != ns || std::size_t(p.shape(0)) != ns)
            throw std::invalid_argument("run_open_loop: begin, end, x1 and p must have one entry per segment");
          std::vector<OpenLoopSegment> segs(ns);
          for (std::size_t i = 0; i < ns; ++i) {
            if (begin.data()[i] < 0 || end.data()[i] < 0)
              throw std::invalid_argument("run_open_loop: segment bounds must be non-negative");
            segs[i] = {std::size_t(begin.data()[i]), std::size_t(end.data()[i]), x1.data()[i], p.data()[i]};
          }
          const std::vector<std::uint8_t> c(cmd.data(), cmd.data() + n);
          py::array_t<double> xo(n), po(n);
          std::fill(xo.mutable_data(), xo.mutable_data() + n, std::nan(""));
          std::fill(po.mutable_data(), po.mutable_data() + n, std::nan(""));
          double* xd = xo.mutable_data();
          double* pd = po.mutable_data();
          {
            py::gil_scoped_release release;
            run_open_loop(pp, c.data(), n, segs.data(), ns, xd, pd);
          }
          return py::make_tuple(xo, po);
        },
        py::arg("plant"), py::arg("cmd"), py::arg("begin"), py::arg("end"), py::arg("x1"), py::arg("p"),
        "Recorded valve commands replayed open loop through the plant, segment by segment "
        "(sim/open_loop.hpp): cmd per tick (bit 0 supply, bit 1 exhaust); each segment [begin, end) "
        "starts at rest at x1 [m] and absolute pressure p [Pa], valves closed. Returns (x1, p) "
        "arrays [m], [Pa] of len(cmd), NaN outside the segments.");

  m.def("run_closed_loop",
        [](const ControllerParams& cp, const PlantParams& pp,
           py::array_t<double, py::array::c_style | py::array::forcecast> ref, bool full_state,
           std::optional<std::vector<std::string>> signals, std::size_t every, const ChangeList& changes) {
          const RunOptions opt = run_options(full_state, changes);
          const LogOptions lo = log_options(signals, every);
          // The loop holds its own copies of the parameters and this of the reference, so that
          // no Python thread can change what the run reads without the GIL.
          ClosedLoop loop(cp, pp, opt, lo);
          const std::vector<double> r = reference_copy(ref);
          RunLog log;
          {
            py::gil_scoped_release release;
            log = loop.run(r.data(), r.size());
          }
          return log_dict(log, loop);
        },
        py::arg("controller"), py::arg("plant"), py::arg("reference"), py::arg("full_state") = false,
        py::arg("signals") = py::none(), py::arg("every") = 1, py::arg("changes") = ChangeList{},
        "Whole closed-loop run in C++; returns a dict of numpy arrays, one entry per 1 ms (per "
        "`every` periods), only the named `signals` if given. The arrays own the C++ buffers. "
        "changes: a plant that changes during the run, [(t [s], PlantChange), ...] (Plant.set_changes).");

  register_table_metrics(m);
}

}  // namespace

void register_laws(py::module_& m);   // laws.cpp
void register_model(py::module_& m);  // laws.cpp
void register_can(py::module_& m);    // can.cpp
void register_nodes(py::module_& m);  // nodes.cpp
void register_plant_options(py::module_& m);  // plant_options.cpp

// glibc returns the free top of the heap to the kernel once it exceeds the trim threshold (128 kB
// until its dynamic threshold moves), so each run freed its log (1.4 MB for the 9 s benchmark) to
// the kernel and the next run faulted it in again: 250-322 minor faults, ~0.4 ms of a 3 ms
// simulate (docs/PERFORMANCE.md section 2). Fixed thresholds sized for that: blocks up to 4 MiB
// from the heap, up to 8 MiB of free heap kept per malloc arena. Setting them turns glibc's
// dynamic adjustment off for the whole process, so it is the program's choice, not the import's:
// clutchctl.tune_malloc() (the clutchctl command calls it). CLUTCHCTL_MALLOPT=0 refuses it.
static bool tune_malloc() {
#if defined(__GLIBC__)
  const char* env = std::getenv("CLUTCHCTL_MALLOPT");
  if (env != nullptr && std::string(env) == "0") return false;
  // mallopt returns 0 when it refuses a value; then glibc keeps its defaults, which is only slower.
  const bool mmap_set = mallopt(M_MMAP_THRESHOLD, 4 << 20) == 1;
  const bool trim_set = mallopt(M_TRIM_THRESHOLD, 8 << 20) == 1;
  return mmap_set && trim_set;
#else
  return false;
#endif
}

PYBIND11_MODULE(_core, m) {
  m.doc() = "clutchctl C++ core: actuator model, controllers I/II/III, plant, closed loop";
  m.def("tune_malloc", &tune_malloc,
        "Sets glibc's malloc thresholds for the whole process, so that the log a run frees is reused "
        "by the next run instead of going back to the kernel and being faulted in again (0.35-0.45 ms "
        "of a 3 ms simulate; docs/PERFORMANCE.md): blocks up to 4 MiB from the heap, up to 8 MiB of "
        "free heap kept per malloc arena, glibc's dynamic adjustment off. Importing clutchctl does not "
        "call it; the clutchctl command does, for itself. True when set; False without glibc, when "
        "glibc refused a value, or with CLUTCHCTL_MALLOPT=0 in the environment.");
  register_params(m);
  register_laws(m);
  register_runtime(m);
  register_model(m);
  register_can(m);
  register_nodes(m);
  register_plant_options(m);
}
