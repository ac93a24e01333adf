#include "node/node_config.hpp"

#include <cmath>
#include <cstdio>

namespace clutchctl::node {

const char* to_string(SafeState s) noexcept { return s == SafeState::Hold ? "hold" : "exhaust"; }
const char* to_string(Recovery r) noexcept { return r == Recovery::Auto ? "auto" : "enable_toggle"; }

namespace {
bool bad_id(std::uint32_t id) noexcept { return id > 0x7FFu; }

// A signal's coded range in SI units.
double coded_min(const can::SignalLayout& s) noexcept { return s.minimum() * s.unit_si; }
double coded_max(const can::SignalLayout& s) noexcept { return s.maximum() * s.unit_si; }

// "<key> must be <above|below> <limit> <unit>, the <what>: ... (got <value> <unit>)".
std::string outside_coded(const char* key, const char* rel, double limit, const char* what,
                          double value, double to_unit, const char* unit) {
  char b[320];
  std::snprintf(b, sizeof b,
                "%s must be %s %g %s, the %s: a value beyond it decodes saturated at the limit and "
                "would pass as plausible (got %g %s)",
                key, rel, limit * to_unit, unit, what, value * to_unit, unit);
  return b;
}
}  // namespace

std::string ControllerNodeConfig::validate() const {
  // The fields' own limits (the nested structs by their validate(): "controller.", "rationality.", ...).
  std::string e = validate_fields(*this);
  if (!e.empty()) return e;
  // The node builds every type (a type request may select one): each one's parameters count.
  for (const ControllerType t : kNodeTypes) {
    if (t != controller.type) e = with_type(controller, t).validate();
    if (!e.empty()) return "controller." + e;
  }
  if (std::fabs(controller.period - 1e-3) > 1e-12)
    return "controller.period must be 0.001 s: the bus frames are scheduled per 1 ms";
  // The plausible ranges must lie strictly inside what the frames can carry: a sensor beyond
  // the coded range is sent saturated at its edge, and an edge value must still be refused.
  namespace sig = can::sig;
  if (!(controller.x1_meas_min > coded_min(sig::kSnsPosition)))
    return outside_coded("controller.x1_meas_min", "above", coded_min(sig::kSnsPosition),
                         "sensor frame's coded minimum", controller.x1_meas_min, 1e3, "mm");
  if (!(controller.x1_meas_max < coded_max(sig::kSnsPosition)))
    return outside_coded("controller.x1_meas_max", "below", coded_max(sig::kSnsPosition),
                         "sensor frame's coded maximum", controller.x1_meas_max, 1e3, "mm");
  if (!(controller.p_meas_min > coded_min(sig::kSnsPressure)))
    return outside_coded("controller.p_meas_min", "above", coded_min(sig::kSnsPressure),
                         "sensor frame's coded minimum", controller.p_meas_min, 1e-5, "bar");
  if (!(controller.p_meas_max < coded_max(sig::kSnsPressure)))
    return outside_coded("controller.p_meas_max", "below", coded_max(sig::kSnsPressure),
                         "sensor frame's coded maximum", controller.p_meas_max, 1e-5, "bar");
  if (!(controller.model.x1_max < coded_max(sig::kRefPosition)))
    return outside_coded("controller.model.x1_max", "below", coded_max(sig::kRefPosition),
                         "reference frame's coded maximum", controller.model.x1_max, 1e3, "mm");
  // Whole ticks of silence before the timeout trips (5 ms: 5; the 6th trips).
  const long long timeout_ticks =
      static_cast<long long>(std::floor(sensor_timeout / controller.period + 1e-9));
  if (stale_hold_ticks < 0 || stale_hold_ticks >= timeout_ticks)
    return "stale_hold_ticks must be in 0.." + std::to_string(timeout_ticks - 1) +
           " (below sensor_timeout / period, so that the valves close before the timeout trips), got " +
           std::to_string(stale_hold_ticks);
  const std::uint32_t id[] = {ids.sensor,      ids.valve_cmd,  ids.reference,      ids.status,
                              ids.load_estimate, ids.supervisor, ids.sensor_auth, ids.valve_cmd_auth,
                              ids.reference_auth};
  for (int i = 0; i < 9; ++i) {
    if (bad_id(id[i])) return "CAN IDs must be standard 11-bit identifiers (0..0x7FF)";
    for (int j = 0; j < i; ++j)
      if (id[i] == id[j])
        return i < 6 ? "the six CAN IDs must differ"
                     : "the three SecOC authentication IDs must differ from each other and from the six CAN IDs";
  }
  return {};
}

}  // namespace clutchctl::node
