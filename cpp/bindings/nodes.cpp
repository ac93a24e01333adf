// _core.node: the deploy node logic (cpp/node) for Python: the very ControllerNode and
// PlantNode that clutchd and clutch-plant run, for the python-can bridge, replay and tests.
// Frames are (id, bytes); times are integer nanoseconds.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "bindings/fields.hpp"
#include "node/calibration_file.hpp"
#include "node/config.hpp"
#include "node/controller_node.hpp"
#include "node/node_loop.hpp"
#include "node/plant_node.hpp"

namespace py = pybind11;
using namespace clutchctl;
using namespace clutchctl::node;

namespace {

py::bytes payload(const TxFrame& f) { return py::bytes(reinterpret_cast<const char*>(f.data), f.dlc); }

// bytes -> (8-byte buffer, dlc = len(data)); longer than 8 is a user error.
std::pair<std::array<std::uint8_t, 8>, std::uint8_t> rx(const py::bytes& b) {
  const std::string s = b;
  if (s.size() > 8) throw std::invalid_argument("a classic CAN frame has at most 8 data bytes");
  std::array<std::uint8_t, 8> d{};
  std::memcpy(d.data(), s.data(), s.size());
  return {d, static_cast<std::uint8_t>(s.size())};
}

template <class Node>
RxResult on_frame(Node& n, std::uint32_t id, const py::bytes& data, std::int64_t now) {
  auto [d, dlc] = rx(data);
  return n.on_frame(id, d.data(), dlc, now);
}

DaemonConfig parse_or_raise(const std::string& text, const std::string& name) {
  try {
    return parse_config(text, name);
  } catch (const ConfigError& e) {
    throw py::value_error(e.what());
  }
}

}  // namespace

void register_xcp(py::module_& n);  // xcp.cpp

void register_nodes(py::module_& m) {
  py::module_ n = m.def_submodule("node", "deploy node logic: ControllerNode, PlantNode, clutchd's config");

  py::enum_<SafeState>(n, "SafeState").value("HOLD", SafeState::Hold).value("EXHAUST", SafeState::Exhaust);
  py::enum_<Recovery>(n, "Recovery")
      .value("AUTO", Recovery::Auto)
      .value("ENABLE_TOGGLE", Recovery::EnableToggle);
  py::enum_<RxResult>(n, "RxResult")
      .value("ACCEPTED", RxResult::Accepted)
      .value("IGNORED", RxResult::Ignored)
      .value("BAD_DLC", RxResult::BadDlc)
      .value("BAD_CRC", RxResult::BadCrc)
      .value("BAD_COUNTER", RxResult::BadCounter)
      .value("OUT_OF_RANGE", RxResult::OutOfRange)
      .value("AUTH_PENDING", RxResult::AuthPending)
      .value("UNAUTHENTICATED", RxResult::Unauthenticated);
  py::enum_<BusEvent>(n, "BusEvent")
      .value("ERROR_PASSIVE", BusEvent::ErrorPassive)
      .value("BUS_OFF", BusEvent::BusOff)
      .value("RESTARTED", BusEvent::Restarted)
      .value("TX_FAILED", BusEvent::TxFailed)
      .value("TX_OK", BusEvent::TxOk);

  py::class_<CanIds>(n, "CanIds", "CAN identifiers of a deployment (defaults: the DBC)")
      .def(py::init<>())
      .def_readwrite("sensor", &CanIds::sensor)
      .def_readwrite("valve_cmd", &CanIds::valve_cmd)
      .def_readwrite("reference", &CanIds::reference)
      .def_readwrite("status", &CanIds::status)
      .def_readwrite("load_estimate", &CanIds::load_estimate, "controller IV's load estimate frame")
      .def_readwrite("supervisor", &CanIds::supervisor, "the supervisor's state frame");

  bindings::def_params<E2EWindowParams>(n, "E2EWindowParams",
                                        "one stream's E2E state machine, two-sender and loss windows [frames]");
  bindings::def_params<E2EParams>(n, "E2EParams", "E2E supervision: CRC variant, sensor and reference windows");
  bindings::def_params<EscalationParams>(n, "EscalationParams", "escalation of persistent loop overruns [ticks]");

  bindings::def_params<RationalityParams>(n, "RationalityParams",
                                           "the rationality monitors' bounds (docs/SAFETY.md), SI units");
  bindings::def_params<TrackingParams>(n, "TrackingParams", "the tracking monitor (docs/SAFETY.md)");
  bindings::def_params<DriftParams>(n, "DriftParams", "the slow-drift monitor (docs/SAFETY.md)");

  // Every field from its description (ControllerNodeConfig::for_each_field), and the CAN IDs.
  py::class_<ControllerNodeConfig> node_cfg(n, "ControllerNodeConfig", "controller node configuration, SI units");
  node_cfg.def(py::init<>());
  bindings::def_fields(node_cfg);
  node_cfg.def_readwrite("ids", &ControllerNodeConfig::ids)
      .def("validate", &ControllerNodeConfig::validate);

  n.def("parse_config", [](const std::string& text, const std::string& filename) {
        return parse_or_raise(text, filename).node;
      }, py::arg("text"), py::arg("filename") = "<string>",
      "clutchd's TOML configuration -> ControllerNodeConfig; ValueError naming key and line");
  n.def("load_config", [](const std::string& path) {
        try {
          return load_config(path).node;
        } catch (const ConfigError& e) {
          throw py::value_error(e.what());
        }
      }, py::arg("path"));
  n.def("config_keys", &config_keys, "every key of clutchd's configuration file");
  n.def("load_calibrated_plant", [](const std::string& path) {
        try {
          const CalibratedPlant c = load_calibrated_plant(path);
          return py::make_tuple(c.valveset, c.plant);
        } catch (const ConfigError& e) {
          throw py::value_error(e.what());
        }
      }, py::arg("path"), "(valveset, PlantParams) of a clutch.toml, as clutch-plant --plant reads it");
  n.def("apply_belief", [](const ControllerParams& c, const PlantParams& plant) {
        ControllerParams out = c;
        apply_belief(out, plant);
        return out;
      }, py::arg("controller"), py::arg("plant"),
      "a copy of the controller parameters believing the plant: its model and IV's valves "
      "(controller.belief of clutchd)");

  py::class_<ControllerTick>(n, "ControllerTick")
      .def_property_readonly("valve_id", [](const ControllerTick& t) { return t.valve.id; })
      .def_property_readonly("valve", [](const ControllerTick& t) { return payload(t.valve); }, "8 bytes")
      .def_property_readonly("status_id", [](const ControllerTick& t) { return t.status.id; })
      .def_property_readonly("status", [](const ControllerTick& t) {
        return t.has_status ? py::object(payload(t.status)) : py::object(py::none());
      }, "8 bytes or None")
      .def_property_readonly("load_id", [](const ControllerTick& t) { return t.load.id; })
      .def_property_readonly("load", [](const ControllerTick& t) {
        return t.has_load ? py::object(payload(t.load)) : py::object(py::none());
      }, "8 bytes (controller IV's load estimate, with the status) or None")
      .def_property_readonly("supervisor_id", [](const ControllerTick& t) { return t.supervisor.id; })
      .def_property_readonly("supervisor", [](const ControllerTick& t) {
        return t.has_status ? py::object(payload(t.supervisor)) : py::object(py::none());
      }, "8 bytes (the supervisor's state, with the status) or None")
      .def_readonly("cmd", &ControllerTick::cmd)
      .def_readonly("ctrl", &ControllerTick::ctrl)
      .def_readonly("safe", &ControllerTick::safe)
      .def_readonly("enabled", &ControllerTick::enabled)
      .def_readonly("active", &ControllerTick::active, "fault:: bits present now");

  py::class_<ControllerNode>(n, "ControllerNode", "clutchd's node logic (cpp/node/controller_node.hpp)")
      .def(py::init<const ControllerNodeConfig&>(), py::arg("config"))
      .def("on_frame", &on_frame<ControllerNode>, py::arg("can_id"), py::arg("data"), py::arg("now_ns"))
      .def("on_bus_event", &ControllerNode::on_bus_event, py::arg("event"))
      .def("on_timing", &ControllerNode::on_timing, py::arg("lateness_ns"), py::arg("overruns_total"))
      .def("tick", &ControllerNode::tick, py::arg("now_ns"))
      .def("shutdown_frame", [](ControllerNode& c) {
        const TxFrame f = c.shutdown_frame();
        return py::make_tuple(f.id, payload(f));
      }, "(id, bytes): both valves closed")
      .def_property_readonly("safe", &ControllerNode::safe)
      .def_property_readonly("supervisor_state", &ControllerNode::supervisor_state,
                             "what the next supervisor frame carries (E2E states, window counts, escalation)")
      .def_property_readonly("active_type", &ControllerNode::active_type)
      .def("load_estimate", &ControllerNode::load_estimate,
           "controller IV's load estimate (p_std at the latest reference)")
      .def("set_load_estimate", &ControllerNode::set_load_estimate, py::arg("estimate"),
           "start controller IV from a saved estimate (clamped into load_range)")
      // A copy: the node validated its configuration once at construction, and a reference
      // would let Python change it underneath (timeouts, limits, IDs) past that check.
      .def_property_readonly("config", [](const ControllerNode& c) { return c.config(); },
                             "a copy of the configuration (fixed at construction)")
      .def_property_readonly("stats", [](const ControllerNode& c) {
        const ControllerNodeStats& s = c.stats();
        py::dict d;
        d["ticks"] = s.ticks;
        d["sensor_accepted"] = s.sensor_accepted;
        d["sensor_rejected"] = s.sensor_rejected;
        d["reference_accepted"] = s.reference_accepted;
        d["reference_rejected"] = s.reference_rejected;
        d["stale_ticks"] = s.stale_ticks;
        d["stale_held"] = s.stale_held;
        d["stale_closed"] = s.stale_closed;
        d["gap_ticks"] = s.gap_ticks;
        d["bus_off_cleared"] = s.bus_off_cleared;
        d["max_sensor_age_ns"] = s.max_sensor_age_ns;
        d["safe_ticks"] = s.safe_ticks;
        d["trips"] = s.trips;
        d["recoveries"] = s.recoveries;
        d["tx_failed"] = s.tx_failed;
        d["bus_events"] = s.bus_events;
        d["faults_ever"] = s.faults_ever;
        d["escalation_ever"] = s.escalation_ever;
        d["escalation_trips"] = s.escalation_trips;
        d["sensor_e2e_state"] = s.sensor_e2e_state;
        d["reference_e2e_state"] = s.reference_e2e_state;
        d["sender_conflicts"] = s.sender_conflicts;
        d["tracking_trips"] = s.tracking_trips;
        d["drift_trips"] = s.drift_trips;
        d["bus_latches"] = s.bus_latches;
        d["robust_ticks"] = s.robust_ticks;
        return d;
      });

  py::class_<PlantNodeConfig>(n, "PlantNodeConfig", "plant node configuration, SI units")
      .def(py::init<>())
      .def_readwrite("plant", &PlantNodeConfig::plant)
      .def_readwrite("ids", &PlantNodeConfig::ids)
      .def_readwrite("valve_timeout", &PlantNodeConfig::valve_timeout, "[s]")
      .def_readwrite("valve_max_delta", &PlantNodeConfig::valve_max_delta)
      .def_readwrite("e2e_profile", &PlantNodeConfig::e2e_profile, "the E2E CRC variant, as the controller's")
      .def("validate", &PlantNodeConfig::validate);

  py::class_<PlantNode>(n, "PlantNode", "clutch-plant's node logic (cpp/node/plant_node.hpp)")
      .def(py::init<const PlantNodeConfig&>(), py::arg("config"))
      .def("on_frame", &on_frame<PlantNode>, py::arg("can_id"), py::arg("data"), py::arg("now_ns"))
      .def("tick", [](PlantNode& p, std::int64_t now, int periods) {
        if (periods < 0 || periods > 100000) throw std::invalid_argument("periods must be in 0..100000");
        const TxFrame f = p.tick(now, periods);
        return py::make_tuple(f.id, payload(f));
      }, py::arg("now_ns"), py::arg("periods") = 1,
      "advance `periods` periods, then the sensor frame (id, bytes)")
      .def_property_readonly("state", [](const PlantNode& p) {
        const State& x = p.plant().state();
        return py::make_tuple(x(0), x(1), x(2));
      }, "(x1 [m], x2 [m/s], x3 [J])")
      .def_property_readonly("pressure", [](const PlantNode& p) { return p.plant().pressure(); }, "[Pa]")
      .def_property_readonly("time", [](const PlantNode& p) { return p.plant().time(); }, "simulated [s]")
      .def_property_readonly("air_in", [](const PlantNode& p) { return p.plant().air_in(); }, "[kg]")
      .def_property_readonly("air_out", [](const PlantNode& p) { return p.plant().air_out(); }, "[kg]")
      .def_property_readonly("supply_open", [](const PlantNode& p) { return p.plant().supply_open(); })
      .def_property_readonly("exhaust_open", [](const PlantNode& p) { return p.plant().exhaust_open(); })
      .def_property_readonly("command", &PlantNode::command)
      .def_property_readonly("config", [](const PlantNode& p) { return p.config(); },
                             "a copy of the configuration (fixed at construction)")
      .def_property_readonly("stats", [](const PlantNode& p) {
        const PlantNodeStats& s = p.stats();
        py::dict d;
        d["ticks"] = s.ticks;
        d["periods"] = s.periods;
        d["cmd_accepted"] = s.cmd_accepted;
        d["cmd_rejected"] = s.cmd_rejected;
        d["stale_periods"] = s.stale_periods;
        d["skipped_periods"] = s.skipped_periods;
        return d;
      });

  n.def("run_node_loop", [](const ControllerNodeConfig& c, const PlantNodeConfig& p,
                            const py::array_t<double, py::array::c_style | py::array::forcecast>& ref,
                            const std::vector<std::pair<double, PlantChange>>& changes) {
    if (ref.ndim() != 1) throw std::invalid_argument("reference must be one-dimensional");
    for (py::ssize_t i = 0; i < ref.shape(0); ++i)
      if (!std::isfinite(ref.data()[i])) throw std::invalid_argument("reference must be finite");
    ChangeSchedule sched;
    for (const auto& [t, ch] : changes)
      if (!sched.add(t, ch))
        throw std::invalid_argument("change schedule: at most " + std::to_string(ChangeSchedule::kMaxKnots) + " knots");
    if (const std::string e = sched.validate(p.plant.model.P0); !e.empty()) throw std::invalid_argument(e);
    if (const std::string e = p.validate(); !e.empty()) throw std::invalid_argument(e);
    NodeLoopResult r;
    {
      py::gil_scoped_release release;
      r = run_node_loop(c, p, sched, ref.data(), static_cast<std::size_t>(ref.shape(0)));
    }
    py::dict d;
    d["ticks"] = r.ticks;
    d["trips"] = r.trips;
    d["tracking_trips"] = r.tracking_trips;
    d["drift_trips"] = r.drift_trips;
    d["faults_ever"] = r.faults_ever;
    d["max_tracking_ratio"] = r.max_tracking_ratio;
    d["max_creep_ratio"] = r.max_creep_ratio;
    d["max_force_ratio"] = r.max_force_ratio;
    d["max_drift_ratio"] = r.max_drift_ratio;
    py::list log;
    for (const NodeLoopTrip& t : r.trip_log) {
      py::dict e;
      e["tick"] = t.tick;
      e["faults"] = t.faults;
      e["tracking"] = t.tracking;
      e["tracking_rule"] = t.tracking_rule;
      e["drift"] = t.drift;
      e["x1"] = t.x1;
      e["x1_ref"] = t.x1_ref;
      log.append(e);
    }
    d["trip_log"] = log;
    return d;
  }, py::arg("controller"), py::arg("plant"), py::arg("ref"), py::arg("changes") = std::vector<std::pair<double, PlantChange>>{},
  "the controller node and the plant twin in closed loop for the reference [m per 1 ms tick] "
  "(cpp/node/node_loop.hpp): the TCU sends it every 10 ms and acknowledges a latched trip; every trip, "
  "which monitor set it and the real piston then (trip_log: the first 64), the monitors' largest margins");

  py::dict bits;
  for (const auto& b : can::fault::kBits) bits[b.name] = 1u << b.bit;
  n.attr("FAULT_BITS") = bits;
  n.attr("TRIP_FAULTS") = kTripFaults;
  n.attr("RATIONALITY_FAULTS") = kRationalityFaults;
  register_xcp(n);
}
