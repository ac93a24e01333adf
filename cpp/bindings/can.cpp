// _core.can: the CAN frame codec for Python, for the cross-check against cantools and for
// tools. Bytes in, bytes out; layout() returns the codec's own constants so that a test can
// compare them with can/clutchctl.dbc.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstring>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "bindings/fields.hpp"
#include "can/frames.hpp"
#include "can/secoc.hpp"

namespace py = pybind11;
using namespace clutchctl::can;
using clutchctl::bindings::properties_repr;

namespace {

py::bytes to_bytes(const std::uint8_t d[8]) { return py::bytes(reinterpret_cast<const char*>(d), 8); }

// Up to 8 bytes, zero padded; dlc defaults to the length given.
std::pair<std::array<std::uint8_t, 8>, std::uint8_t> frame_data(const py::bytes& b, std::optional<int> dlc) {
  const std::string s = b;
  if (s.size() > 8) throw std::invalid_argument("a classic CAN frame has at most 8 data bytes");
  std::array<std::uint8_t, 8> d{};
  std::memcpy(d.data(), s.data(), s.size());
  const int n = dlc ? *dlc : static_cast<int>(s.size());
  if (n < 0 || n > 15) throw std::invalid_argument("dlc must be 0..15");
  return {d, static_cast<std::uint8_t>(n)};
}

// (status, frame): a typed pair, so that the stubs say tuple[DecodeStatus, SensorFrame] etc.
template <class F>
std::pair<DecodeStatus, F> decode_as(const py::bytes& b, std::optional<int> dlc, E2EProfile profile) {
  auto [d, n] = frame_data(b, dlc);
  F f;
  const DecodeStatus st = decode(d.data(), n, f, profile);
  return {st, f};
}

// Frames of one kind at once, for a log's hundreds of thousands (calibration/record.py): data an
// (n, 8) uint8 array, dlc n values; the status (DecodeStatus as int8) and each field an array,
// the frame's decode() one row at a time (a frame that fails gets decode's safe values).
using U8Rows = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>;

template <class F, class Fill>
std::map<std::string, py::array> decode_rows(const U8Rows& data, const U8Rows& dlc, E2EProfile profile, const char* const* names, Fill fill) {
  if (data.ndim() != 2 || data.shape(1) != 8) throw std::invalid_argument("data must be an (n, 8) uint8 array");
  const py::ssize_t n = data.shape(0);
  if (dlc.ndim() != 1 || dlc.shape(0) != n) throw std::invalid_argument("dlc must have one value per row of data");
  py::array_t<std::int8_t> status(n);
  py::array_t<double> a(n), b(n), c(n);
  auto d = data.unchecked<2>();
  auto l = dlc.unchecked<1>();
  auto st = status.mutable_unchecked<1>();
  auto A = a.mutable_unchecked<1>(), B = b.mutable_unchecked<1>(), C = c.mutable_unchecked<1>();
  {
    py::gil_scoped_release free;
    for (py::ssize_t i = 0; i < n; ++i) {
      F f;
      st(i) = static_cast<std::int8_t>(decode(d.data(i, 0), l(i), f, profile));
      fill(f, A(i), B(i), C(i));
    }
  }
  return {{"status", status}, {names[0], a}, {names[1], b}, {names[2], c}};
}

template <class F>
py::bytes encode_frame(const F& f, E2EProfile profile) {
  std::uint8_t d[8];
  encode(f, d, profile);
  return to_bytes(d);
}

}  // namespace

void register_can(py::module_& m) {
  py::module_ c = m.def_submodule("can", "CAN frame codec (can/clutchctl.dbc), SI units");

  c.attr("SENSOR_ID") = kSensorId;
  c.attr("VALVE_CMD_ID") = kValveCmdId;
  c.attr("REFERENCE_ID") = kReferenceId;
  c.attr("STATUS_ID") = kStatusId;
  c.attr("LOAD_ESTIMATE_ID") = kLoadEstimateId;
  c.attr("SUPERVISOR_ID") = kSupervisorId;
  c.attr("COUNTER_MAX") = kCounterMax;
  c.attr("COUNTER_INVALID") = kCounterInvalid;
  c.attr("CRC_POLY") = kCrcPoly;
  c.attr("CRC_INIT") = kCrcInit;
  c.attr("CRC_XOR_OUT") = kCrcXorOut;

  py::enum_<DecodeStatus>(c, "DecodeStatus")
      .value("OK", DecodeStatus::Ok)
      .value("BAD_DLC", DecodeStatus::BadDlc)
      .value("BAD_CRC", DecodeStatus::BadCrc)
      .value("BAD_COUNTER", DecodeStatus::BadCounter)
      .value("OUT_OF_RANGE", DecodeStatus::OutOfRange);
  py::enum_<CounterStatus>(c, "CounterStatus")
      .value("INITIAL", CounterStatus::Initial)
      .value("OK", CounterStatus::Ok)
      .value("OK_SOME_LOST", CounterStatus::OkSomeLost)
      .value("REPEATED", CounterStatus::Repeated)
      .value("WRONG_SEQUENCE", CounterStatus::WrongSequence)
      .value("INVALID", CounterStatus::Invalid);
  py::enum_<LawCode>(c, "LawCode")
      .value("OFF", LawCode::Off)
      .value("LOCAL", LawCode::Local)
      .value("GLOBAL", LawCode::Global);
  py::enum_<OffReasonCode>(c, "OffReasonCode")
      .value("NONE", OffReasonCode::None)
      .value("DEAD_BAND", OffReasonCode::DeadBand)
      .value("NEAR_ZERO", OffReasonCode::NearZero)
      .value("BAD_REFERENCE", OffReasonCode::BadReference)
      .value("BAD_POSITION", OffReasonCode::BadPosition)
      .value("BAD_PRESSURE", OffReasonCode::BadPressure)
      .value("BAD_VELOCITY", OffReasonCode::BadVelocity)
      .value("SETTLING", OffReasonCode::Settling)
      .value("HOLDING", OffReasonCode::Holding);
  py::enum_<TypeCode>(c, "TypeCode")
      .value("UNSPECIFIED", TypeCode::Unspecified)
      .value("LOCAL", TypeCode::Local)
      .value("GLOBAL", TypeCode::Global)
      .value("COMBINED", TypeCode::Combined)
      .value("ROBUST", TypeCode::Robust)
      .value("PID", TypeCode::Pid)
      .value("SMC", TypeCode::Smc);
  py::enum_<RobustModeCode>(c, "RobustModeCode")
      .value("SETTLE", RobustModeCode::Settle)
      .value("MOVE", RobustModeCode::Move)
      .value("PULSE", RobustModeCode::Pulse)
      .value("HOLD", RobustModeCode::Hold)
      .value("RELEASE", RobustModeCode::Release);

  py::enum_<E2EProfile>(c, "E2EProfile", "the E2E CRC variant (same byte positions)")
      .value("CLUTCHCTL", E2EProfile::Clutchctl)
      .value("AUTOSAR_P1", E2EProfile::AutosarP1);
  py::class_<SensorFrame>(c, "SensorFrame")
      .def(py::init([](double x1_m, double p_pa, std::uint8_t counter) { return SensorFrame{x1_m, p_pa, counter}; }),
           py::arg("x1_m") = 0.0, py::arg("p_pa") = 1.095e5, py::arg("counter") = 0)
      .def_readwrite("x1_m", &SensorFrame::x1_m, "position [m]")
      .def_readwrite("p_pa", &SensorFrame::p_pa, "absolute pressure [Pa]")
      .def_readwrite("counter", &SensorFrame::counter)
      .def("__repr__", &properties_repr);
  py::class_<ValveCmdFrame>(c, "ValveCmdFrame")
      .def(py::init([](bool s, bool e, std::uint8_t counter) { return ValveCmdFrame{s, e, counter}; }),
           py::arg("supply") = false, py::arg("exhaust") = false, py::arg("counter") = 0)
      .def_readwrite("supply", &ValveCmdFrame::supply)
      .def_readwrite("exhaust", &ValveCmdFrame::exhaust)
      .def_readwrite("counter", &ValveCmdFrame::counter)
      .def("__repr__", &properties_repr);
  py::class_<ReferenceFrame>(c, "ReferenceFrame")
      .def(py::init([](double x, bool en, TypeCode t, std::uint8_t counter) { return ReferenceFrame{x, en, t, counter}; }),
           py::arg("x1_ref_m") = 0.0, py::arg("enable") = false,
           py::arg("type_request") = TypeCode::Unspecified, py::arg("counter") = 0)
      .def_readwrite("x1_ref_m", &ReferenceFrame::x1_ref_m, "reference position [m]")
      .def_readwrite("enable", &ReferenceFrame::enable)
      .def_readwrite("type_request", &ReferenceFrame::type_request)
      .def_readwrite("counter", &ReferenceFrame::counter)
      .def("__repr__", &properties_repr);
  py::class_<StatusFrame>(c, "StatusFrame")
      .def(py::init([](LawCode law, bool enabled, bool timing_limited, OffReasonCode off_reason,
                       TypeCode controller_type, std::uint16_t faults, std::uint8_t overruns,
                       double max_lateness_s, std::uint8_t sensor_rx_errors,
                       std::uint8_t reference_rx_errors, std::uint8_t counter) {
             return StatusFrame{law, enabled, timing_limited, off_reason, controller_type, faults,
                                overruns, max_lateness_s, sensor_rx_errors, reference_rx_errors, counter};
           }),
           py::arg("law") = LawCode::Off, py::arg("enabled") = false, py::arg("timing_limited") = false,
           py::arg("off_reason") = OffReasonCode::None, py::arg("controller_type") = TypeCode::Unspecified,
           py::arg("faults") = 0, py::arg("overruns") = 0, py::arg("max_lateness_s") = 0.0,
           py::arg("sensor_rx_errors") = 0, py::arg("reference_rx_errors") = 0, py::arg("counter") = 0)
      .def_readwrite("law", &StatusFrame::law)
      .def_readwrite("enabled", &StatusFrame::enabled)
      .def_readwrite("timing_limited", &StatusFrame::timing_limited)
      .def_readwrite("off_reason", &StatusFrame::off_reason)
      .def_readwrite("controller_type", &StatusFrame::controller_type)
      .def_readwrite("faults", &StatusFrame::faults)
      .def_readwrite("overruns", &StatusFrame::overruns)
      .def_readwrite("max_lateness_s", &StatusFrame::max_lateness_s, "[s]")
      .def_readwrite("sensor_rx_errors", &StatusFrame::sensor_rx_errors)
      .def_readwrite("reference_rx_errors", &StatusFrame::reference_rx_errors)
      .def_readwrite("counter", &StatusFrame::counter)
      .def("__repr__", &properties_repr);
  py::class_<LoadEstimateFrame>(c, "LoadEstimateFrame", "controller IV's load estimate (ID 0x181)")
      .def(py::init([](RobustModeCode mode, std::uint8_t updates, double Kl, double Ml, double Ll,
                       double Fc, double p_eq_std, std::uint8_t counter) {
             return LoadEstimateFrame{mode, updates, Kl, Ml, Ll, Fc, p_eq_std, counter};
           }),
           py::arg("mode") = RobustModeCode::Settle, py::arg("updates") = 0, py::arg("Kl_n") = 0.0,
           py::arg("Ml_n_per_m") = 0.0, py::arg("Ll_per_m") = 0.0, py::arg("Fc_n") = 0.0,
           py::arg("p_eq_std_pa") = 0.0, py::arg("counter") = 0)
      .def_readwrite("mode", &LoadEstimateFrame::mode)
      .def_readwrite("updates", &LoadEstimateFrame::updates, "rest points used, saturating at 15")
      .def_readwrite("Kl_n", &LoadEstimateFrame::Kl_n, "[N]")
      .def_readwrite("Ml_n_per_m", &LoadEstimateFrame::Ml_n_per_m, "[N/m]")
      .def_readwrite("Ll_per_m", &LoadEstimateFrame::Ll_per_m, "[1/m]")
      .def_readwrite("Fc_n", &LoadEstimateFrame::Fc_n, "[N]")
      .def_readwrite("p_eq_std_pa", &LoadEstimateFrame::p_eq_std_pa, "[Pa]")
      .def_readwrite("counter", &LoadEstimateFrame::counter)
      .def("__repr__", &properties_repr);

  py::class_<SupervisorFrame>(c, "SupervisorFrame", "the supervisor's state (ID 0x182), with the status")
      .def(py::init<>())
      .def_readwrite("sensor_e2e_state", &SupervisorFrame::sensor_e2e_state, "0 NoData, 1 Init, 2 Valid, 3 Invalid")
      .def_readwrite("reference_e2e_state", &SupervisorFrame::reference_e2e_state)
      .def_readwrite("escalation", &SupervisorFrame::escalation, "escalation bits present now")
      .def_readwrite("sensor_ok", &SupervisorFrame::sensor_ok)
      .def_readwrite("sensor_errors", &SupervisorFrame::sensor_errors)
      .def_readwrite("reference_ok", &SupervisorFrame::reference_ok)
      .def_readwrite("reference_errors", &SupervisorFrame::reference_errors)
      .def_readwrite("overrun_ticks", &SupervisorFrame::overrun_ticks)
      .def_readwrite("sensor_lost", &SupervisorFrame::sensor_lost)
      .def_readwrite("counter", &SupervisorFrame::counter)
      .def("__repr__", &properties_repr);

  const auto clutchctl_crc = py::arg("profile") = E2EProfile::Clutchctl;
  c.def("encode", &encode_frame<SensorFrame>, py::arg("frame"), clutchctl_crc,
        "8 data bytes, counter and CRC included");
  c.def("encode", &encode_frame<ValveCmdFrame>, py::arg("frame"), clutchctl_crc);
  c.def("encode", &encode_frame<ReferenceFrame>, py::arg("frame"), clutchctl_crc);
  c.def("encode", &encode_frame<StatusFrame>, py::arg("frame"), clutchctl_crc);
  c.def("encode", &encode_frame<LoadEstimateFrame>, py::arg("frame"), clutchctl_crc);
  c.def("encode", &encode_frame<SupervisorFrame>, py::arg("frame"), clutchctl_crc);
  const char* dec_doc = "(DecodeStatus, frame); dlc defaults to len(data)";
  c.def("decode_sensor", &decode_as<SensorFrame>, py::arg("data"), py::arg("dlc") = py::none(), clutchctl_crc, dec_doc);
  c.def("decode_valve_cmd", &decode_as<ValveCmdFrame>, py::arg("data"), py::arg("dlc") = py::none(), clutchctl_crc, dec_doc);
  c.def("decode_reference", &decode_as<ReferenceFrame>, py::arg("data"), py::arg("dlc") = py::none(), clutchctl_crc, dec_doc);
  c.def("decode_status", &decode_as<StatusFrame>, py::arg("data"), py::arg("dlc") = py::none(), clutchctl_crc, dec_doc);
  c.def("decode_load_estimate", &decode_as<LoadEstimateFrame>, py::arg("data"), py::arg("dlc") = py::none(), clutchctl_crc,
        dec_doc);
  c.def("decode_supervisor", &decode_as<SupervisorFrame>, py::arg("data"), py::arg("dlc") = py::none(),
        clutchctl_crc, dec_doc);

  static const char* const sensor_names[] = {"x1_m", "p_pa", "counter"};
  static const char* const valve_names[] = {"supply", "exhaust", "counter"};
  const char* many_doc = "decode of each row of an (n, 8) uint8 array with its dlc: a dict of arrays, 'status' "
                         "(DecodeStatus values as int8) and the frame's fields";
  c.def("decode_sensor_many", [](const U8Rows& data, const U8Rows& dlc, E2EProfile profile) {
        return decode_rows<SensorFrame>(data, dlc, profile, sensor_names, [](const SensorFrame& f, double& a, double& b, double& k) {
          a = f.x1_m;
          b = f.p_pa;
          k = f.counter;
        });
      }, py::arg("data"), py::arg("dlc"), clutchctl_crc, many_doc);
  c.def("decode_valve_cmd_many", [](const U8Rows& data, const U8Rows& dlc, E2EProfile profile) {
        return decode_rows<ValveCmdFrame>(data, dlc, profile, valve_names, [](const ValveCmdFrame& f, double& a, double& b, double& k) {
          a = f.supply;
          b = f.exhaust;
          k = f.counter;
        });
      }, py::arg("data"), py::arg("dlc"), clutchctl_crc, many_doc);

  c.def("crc8_j1850", [](const py::bytes& b) {
        const std::string s = b;
        return crc8_j1850(reinterpret_cast<const std::uint8_t*>(s.data()), s.size());
      }, py::arg("data"), "CRC-8 SAE J1850 (poly 0x1D, init 0xFF, xor-out 0xFF)");
  c.def("e2e_crc", [](std::uint16_t data_id, const py::bytes& b, E2EProfile profile) {
        auto fd = frame_data(b, std::nullopt);
        return e2e_crc(data_id, fd.first.data(), profile);
      }, py::arg("data_id"), py::arg("data"), clutchctl_crc, "E2E CRC over Data ID (low, high) and data[1..7]");
  c.def("next_counter", &next_counter, py::arg("counter"));
  c.def("counter_delta", &counter_delta, py::arg("last"), py::arg("received"));
  c.def("check_counter", &check_counter, py::arg("last"), py::arg("received"), py::arg("max_delta") = 1);
  py::class_<CounterTracker>(c, "CounterTracker")
      .def(py::init<std::uint8_t>(), py::arg("max_delta") = 1)
      .def("update", &CounterTracker::update, py::arg("received"))
      .def("reset", &CounterTracker::reset)
      .def_property_readonly("lost", &CounterTracker::lost)
      .def_property_readonly("max_delta", &CounterTracker::max_delta);

  c.def("layout", [] {
    py::list out;
    auto add = [&out](const SignalLayout& s) {
      py::dict d;
      d["frame_id"] = s.frame_id;
      d["name"] = s.name;
      d["start_bit"] = s.start_bit;
      d["length"] = s.length;
      d["is_signed"] = s.is_signed;
      d["byte_order"] = "little_endian";
      d["scale"] = s.scale;
      d["offset"] = s.offset;
      d["minimum"] = s.minimum();
      d["maximum"] = s.maximum();
      d["raw_min"] = s.raw_min;
      d["raw_max"] = s.raw_max;
      d["raw_invalid"] = s.raw_invalid >= 0 ? py::object(py::int_(s.raw_invalid)) : py::object(py::none());
      d["unit"] = s.unit;
      d["unit_si"] = s.unit_si;
      out.append(d);
    };
    for (const SignalLayout& s : kSignals) add(s);
    for (const SignalLayout& s : secoc::kAuthSignals) add(s);
    return out;
  }, "the codec's signal constants, one dict per signal (DBC units), the SecOC authentication frames' last");
  c.def("frames", [] {
    py::list out;
    auto add = [&out](const FrameLayout& f, bool auth) {
      py::dict d;
      d["id"] = f.id;
      d["name"] = f.name;
      d["data_id"] = f.data_id;
      d["dlc"] = f.dlc;
      d["cycle_s"] = f.cycle_s;
      d["sender"] = f.sender;
      d["secoc_auth"] = auth;
      out.append(d);
    };
    for (const FrameLayout& f : kFrames) add(f, false);
    for (const FrameLayout& f : secoc::kAuthFrames) add(f, true);
    return out;
  }, "the codec's frame constants; secoc_auth: a SecOC authentication frame (sent only with a key)");
  c.def("fault_bits", [] {
    py::dict d;
    for (const fault::Bit& b : fault::kBits) d[b.name] = b.bit;
    return d;
  }, "STS_FaultCode bit numbers by name");
  c.def("escalation_bits", [] {
    py::dict d;
    for (const escalation::Bit& b : escalation::kBits) d[b.name] = b.bit;
    return d;
  }, "SUP_Escalation bit numbers by name");
}
