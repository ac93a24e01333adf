// The controller node's configuration (ControllerNodeConfig) with every safety key described
// once (for_each_field, model/fields.hpp): the field checks of validate(), clutchd's
// configuration keys (node/config.cpp reads them from this visitor), the Python properties and
// docs/PARAMETERS.md. The cross-field checks follow in validate() (node_config.cpp).
// Configure time only.
#pragma once

#include <cstdint>
#include <string>

#include "controller/controller.hpp"
#include "model/fields.hpp"
#include "node/e2e.hpp"
#include "node/node_common.hpp"
#include "node/rationality.hpp"
#include "node/tracking.hpp"

namespace clutchctl::node {

// What the valves do while the node does not trust its inputs (docs/DEPLOY.md, "Safe state").
enum class SafeState : std::uint8_t {
  Hold = 0,     // both valves closed: the chamber keeps its air, the clutch stays where it is
  Exhaust = 1,  // supply closed at once, exhaust open (within the valve timing): the clutch engages
};
// How the node leaves the safe state once every fault condition has cleared.
enum class Recovery : std::uint8_t {
  Auto = 0,          // after recovery_frames good sensor frames in a row and a fresh reference
  EnableToggle = 1,  // as Auto, and the TCU must also send enable = 0 then enable = 1
};
const char* to_string(SafeState s) noexcept;
const char* to_string(Recovery r) noexcept;

// The controllers a node builds (a type request on the bus may select any), in ControllerType
// order, and one's parameters from the configured ones.
inline constexpr ControllerType kNodeTypes[] = {ControllerType::Local,  ControllerType::Global,
                                                ControllerType::Combined, ControllerType::Robust,
                                                ControllerType::Pid,    ControllerType::Smc};
inline ControllerParams with_type(ControllerParams p, ControllerType t) {
  p.type = t;
  return p;
}

constexpr int kOverrunMaxWindow = 1000;

// Escalation of faults that each close the valves for a tick, or trip and recover, but never
// latch on their own (config: safety.escalation.<field>). Frame loss and E2E errors escalate
// per stream through E2EWindowParams (node/e2e.hpp).
struct EscalationParams {
  // A loop overrun closes the valves for one (gap) tick; this many ticks with an overrun among
  // the last overrun_window trip (a loop overrunning every period: at the overrun_limit-th).
  // 20 % over 1000 ticks: a burst of overload (a busy test machine: 3 of 4 periods missed for
  // 200 ms) is still only gap ticks, a loop that keeps missing its deadline trips.
  int overrun_window = 1000;
  int overrun_limit = 200;
  // Bus trouble: bus-off entries, error-passive reports and failed sends after a good one, each
  // one event. A healthy bus has none; one bus-off recovers as before. This many among the last
  // bus_window ticks latch the safe state (BusTrouble) until the TCU's enable = 0 (then the
  // configured recovery): a bus that keeps failing is not one the loop can rely on.
  int bus_window = 1000;
  int bus_limit = 5;

  template <class F> static void for_each_field(F&& fn) {
    using namespace field;
    using S = EscalationParams;
    fn(range("overrun_window", "", 1.0, kOverrunMaxWindow, "ticks over which loop overruns are counted"),
       &S::overrun_window);
    fn(range("overrun_limit", "", 1.0, kOverrunMaxWindow, "ticks with an overrun in the window that trip"),
       &S::overrun_limit);
    fn(range("bus_window", "", 1.0, kOverrunMaxWindow,
             "ticks over which bus events (bus-off, error passive, failed sends) are counted"),
       &S::bus_window);
    fn(range("bus_limit", "", 1.0, kOverrunMaxWindow,
             "bus events in the window that latch the safe state until the TCU's enable = 0"),
       &S::bus_limit);
  }
  std::string validate() const {
    std::string e = validate_fields(*this);
    if (e.empty() && overrun_limit > overrun_window)
      e = must_be("overrun_limit", "at most overrun_window (" + std::to_string(overrun_window) + ")",
                  std::to_string(overrun_limit));
    return e;
  }
};

struct ControllerNodeConfig {
  ControllerParams controller;   // law, model, gains, valve timing limits, plausibility ranges
  CanIds ids;
  double sensor_timeout = 5e-3;       // [s] no accepted sensor frame for longer: fault
  double reference_timeout = 50e-3;   // [s] no accepted reference frame for longer: fault
  int e2e_error_limit = 2;            // consecutive rejected frames of one kind: fault
  int sensor_max_delta = 3;           // counter jumps up to this accepted (delta - 1 lost), 1..14
  int reference_max_delta = 3;
  int status_every = 10;              // status frame every this many ticks (10 = 10 ms)
  SafeState safe_state = SafeState::Hold;
  Recovery recovery = Recovery::Auto;
  int recovery_frames = 10;           // good sensor frames in a row needed to recover
  // Ticks without a new sensor sample (the frame came late or was rejected) for which the
  // last command is held; from the next one on both valves close (through the valve limits)
  // until a sample arrives. Must end before the sensor timeout: 0 .. timeout / period - 1.
  int stale_hold_ticks = 1;
  RationalityParams rationality;      // plausibility of valid sensor frames (node/rationality.hpp)
  TrackingParams tracking;            // the piston against its target (node/tracking.hpp)
  DriftParams drift;                  // slow drift of the air with the valves closed (node/tracking.hpp)
  E2EParams e2e;                      // E2E windows per stream and the CRC variant (node/e2e.hpp)
  EscalationParams escalation;        // persistent overruns, bus trouble

  // Every field but `ids` (CanIds: the can.* keys), each under its clutchd key (field::keyed;
  // the nested structs: the table of their fields).
  template <class F> static void for_each_field(F&& fn) {
    using namespace field;
    using S = ControllerNodeConfig;
    fn(keyed(plain("controller", "the controller: law, model, gains, valve timing, plausible readings"),
             "controller"),
       &S::controller);
    fn(keyed(range("sensor_timeout", "s", 1e-3, 10.0, "no accepted sensor frame for longer: SensorTimeout"),
             "safety.sensor_timeout_ms", 1e-3, "ms"),
       &S::sensor_timeout);
    fn(keyed(range("reference_timeout", "s", 1e-3, 10.0,
                   "no accepted reference frame for longer: ReferenceTimeout (5 reference periods)"),
             "safety.reference_timeout_ms", 1e-3, "ms"),
       &S::reference_timeout);
    fn(keyed(range("e2e_error_limit", "", 1.0, 1000.0, "rejected frames of one stream in a row that trip"),
             "safety.e2e_error_limit"),
       &S::e2e_error_limit);
    fn(keyed(range("sensor_max_delta", "", 1.0, can::kCounterMax,
                   "sensor counter jump accepted (delta - 1 frames lost)"),
             "safety.sensor_max_delta"),
       &S::sensor_max_delta);
    fn(keyed(range("reference_max_delta", "", 1.0, can::kCounterMax, "the same for the reference"),
             "safety.reference_max_delta"),
       &S::reference_max_delta);
    fn(keyed(range("status_every", "", 1.0, 60000.0, "status frame period [ticks = ms]"), "status.period_ms"),
       &S::status_every);
    fn(keyed(range("safe_state", "", 0.0, 1.0, "valves in the safe state: hold (both closed) or exhaust", 0,
                   "\"hold\" or \"exhaust\""),
             "safety.safe_state"),
       &S::safe_state);
    fn(keyed(range("recovery", "", 0.0, 1.0,
                   "how the safe state ends: auto, or enable_toggle (also the TCU's enable 0 -> 1)", 0,
                   "\"auto\" or \"enable_toggle\""),
             "safety.recovery"),
       &S::recovery);
    fn(keyed(range("recovery_frames", "", 1.0, 60000.0, "plausible sensor frames in a row needed to recover"),
             "safety.recovery_frames"),
       &S::recovery_frames);
    // The upper limit here is the key's; validate() then asks for less than the timeout.
    fn(keyed(range("stale_hold_ticks", "", 0.0, 9999.0,
                   "ticks without a new sensor sample that hold the last command; then both close "
                   "(below sensor_timeout / period)"),
             "safety.stale_hold_ticks"),
       &S::stale_hold_ticks);
    fn(keyed(plain("rationality", "the rationality monitors (docs/SAFETY.md)"), "safety.rationality"),
       &S::rationality);
    fn(keyed(plain("tracking", "the tracking monitor (docs/SAFETY.md)"), "safety.tracking"), &S::tracking);
    fn(keyed(plain("drift", "the slow-drift monitor (docs/SAFETY.md)"), "safety.drift"), &S::drift);
    fn(keyed(plain("e2e", "the E2E windows and CRC variant (docs/SAFETY.md)"), "safety.e2e"), &S::e2e);
    fn(keyed(plain("escalation", "escalation of overruns and bus trouble (docs/SAFETY.md)"), "safety.escalation"),
       &S::escalation);
  }

  // "" if usable, else one line naming the field (configure time): the fields' limits from
  // the visitor, then the checks across fields (node_config.cpp).
  std::string validate() const;
};

}  // namespace clutchctl::node
