// The controller node's safety supervisor (docs/DEPLOY.md, "Fail-safe"): which fault
// conditions hold (input timeouts, E2E errors, implausible values, bus-off, failed sends),
// the safe state they trip, and the way back out (recovery). It keeps its own state; the
// controller node tells it what the frame step accepted or rejected and what the bus did, and
// asks it for a verdict once per tick. Pure and real-time safe like the node: no allocation,
// no locks, no throw.
#pragma once

#include <cstdint>

#include "can/frames.hpp"
#include "model/fields.hpp"
#include "node/e2e.hpp"
#include "node/node_common.hpp"
#include "node/node_config.hpp"
#include "node/rationality.hpp"
#include "node/tracking.hpp"

namespace clutchctl::node {

struct ControllerNodeStats;  // node/controller_node.hpp

// A bus-off also clears (without CAN_ERR_RESTARTED, e.g. after `ip link set can0 down/up`)
// once this many valve commands in a row were queued and this many frames were accepted
// since the bus-off: in bus-off the controller receives nothing, so accepted frames mean
// the bus is back.
constexpr int kBusOffClearFrames = 10;

// Which faults trip the safe state (the others are reported only).
constexpr std::uint16_t kTripFaults =
    can::fault::kSensorTimeout | can::fault::kSensorE2E | can::fault::kReferenceTimeout |
    can::fault::kReferenceE2E | can::fault::kBadPosition | can::fault::kBadPressure |
    can::fault::kBadReference | can::fault::kCanBusOff | can::fault::kTxFailed | can::fault::kPositionRate |
    can::fault::kPressureRate | can::fault::kPositionStuck | can::fault::kPressureStuck |
    can::fault::kModelInconsistent;
// The rationality monitors' bits: latched until the TCU sends enable = 0 (a sensor that lies
// in valid frames does not heal by itself; the TCU acknowledges before the node acts again).
constexpr std::uint16_t kRationalityFaults = can::fault::kPositionRate | can::fault::kPressureRate |
                                             can::fault::kPositionStuck | can::fault::kPressureStuck |
                                             can::fault::kModelInconsistent;

// The received frame kinds the supervisor watches.
enum class Input : std::uint8_t { Sensor = 0, Reference = 1 };

// The supervisor's word on one tick.
struct Verdict {
  std::uint16_t active = 0;   // fault conditions present now (fault:: bits)
  bool safe = true;           // the node is in its safe state
  bool sensor_ok = false;     // a sample has arrived and no sensor fault holds
  bool reference_ok = false;  // a reference has arrived and no reference fault holds
  bool restart = false;       // left the safe state after a sensor fault: the controller's
                              // velocity filter is stale, restart it
  std::uint8_t escalation = 0;  // can::escalation:: bits present now (each one trips)
};

// What the status frame reports since the previous one.
struct FaultReport {
  std::uint16_t seen = 0;                // fault bits
  std::uint8_t sensor_rx_errors = 0;     // rejected frames (saturating at 255)
  std::uint8_t reference_rx_errors = 0;
};

class Supervisor {
 public:
  // From a validated configuration (ControllerNode checks it first).
  explicit Supervisor(const ControllerNodeConfig& cfg) noexcept;

  // The E2E window monitors of the stream (node/e2e.hpp), once per frame of its ID: `intact` as
  // decoded (DLC, CRC, codes), `counter` the counter check's verdict, `d` its bytes.
  void e2e_checked(Input in, bool intact, can::CounterStatus counter, const std::uint8_t d[8]) noexcept {
    e2e_[static_cast<std::uint8_t>(in)].on_frame(intact, counter, d);
  }
  // The frame step's outcome for each sensor or reference frame it decoded and E2E-checked.
  void rejected(Input in, ControllerNodeStats& st) noexcept;
  void accepted(const can::SensorFrame& f, std::int64_t now_ns, ControllerNodeStats& st) noexcept;
  void accepted(const can::ReferenceFrame& f, std::int64_t now_ns, ControllerNodeStats& st) noexcept;

  void on_bus_event(BusEvent e, ControllerNodeStats& st) noexcept;
  // Fault bits that are reported but trip nothing (a loop overrun).
  void note(std::uint16_t bits) noexcept { seen_ |= bits; }
  // The loop overran before this tick (counted towards escalation at the next tick()).
  void on_overrun() noexcept { overran_ = true; }
  // The samples of this period do not follow the last ones by one period (a loop overrun, a
  // read backlog): the rationality monitors start afresh rather than judge a step of several
  // periods as one, from the sample after this tick's (tick()): after a stall of the whole
  // machine the sample read in the gap tick can be one queued before the stall and the next
  // one the sensor's first after it, a step of several periods that would follow it as one
  // (seen in the SocketCAN VM tests: a 13-period catch-up of the plant twin tripped
  // PositionRate's acceleration bound).
  void on_gap() noexcept { gap_ = true; }
  // The valve command sent this tick, for the rationality monitors' air balance.
  void on_command(bool supply, bool exhaust) noexcept {
    rationality_.on_command(supply, exhaust);
    drift_.on_command(supply, exhaust);
    last_supply_ = supply;
    last_exhaust_ = exhaust;
  }

  // Once per tick, on the latest accepted sample and reference: evaluates the fault
  // conditions, trips the safe state or recovers from it.
  Verdict tick(std::int64_t now_ns, const can::SensorFrame& sample, const can::ReferenceFrame& ref,
               ControllerNodeStats& st) noexcept;

  // For the status frame: what was seen since the previous call, which clears it.
  FaultReport take_report() noexcept;
  // For the supervisor frame: the E2E state machines and the escalation monitors now.
  can::SupervisorFrame supervisor_state() const noexcept;
  const E2EMonitor& e2e(Input in) const noexcept { return e2e_[static_cast<std::uint8_t>(in)]; }

  bool safe() const noexcept { return safe_; }
  const Rationality& rationality() const noexcept { return rationality_; }
  const TrackingMonitor& tracking() const noexcept { return tracking_; }
  const DriftMonitor& drift() const noexcept { return drift_; }
  bool bus_latched() const noexcept { return bus_latched_; }

 private:
  struct Stream {  // one received frame kind
    std::int64_t last_ns = 0;
    bool have = false;
    int consecutive_errors = 0;
    std::uint8_t errors_since_status = 0;
  };
  Stream& stream(Input in) noexcept { return streams_[static_cast<std::uint8_t>(in)]; }
  const Stream& stream(Input in) const noexcept { return streams_[static_cast<std::uint8_t>(in)]; }
  void alive(Stream& s, std::int64_t now_ns, ControllerNodeStats& st) noexcept;
  std::uint16_t evaluate(std::int64_t now_ns, const can::SensorFrame& sample,
                         const can::ReferenceFrame& ref, ControllerNodeStats& st) const noexcept;
  std::uint8_t escalation() const noexcept;  // the window monitors that hold now
  bool plausible(const can::SensorFrame& f) const noexcept;
  void bus_traffic_ok(ControllerNodeStats& st) noexcept;
  void bus_event() noexcept;  // one bus event towards the BusTrouble latch  // clears bus_off_ once both runs reach kBusOffClearFrames

  // From the configuration.
  std::int64_t sensor_timeout_ns_, reference_timeout_ns_;
  int e2e_error_limit_, recovery_frames_;
  Recovery recovery_;
  double x1_meas_min_, x1_meas_max_, p_meas_min_, p_meas_max_;  // plausible samples [m], [Pa]
  double x1_ref_max_;                                             // plausible targets [m]

  Stream streams_[2];
  bool safe_ = true;                // start safe until the inputs are trusted
  int good_sensor_run_ = 0;         // accepted plausible sensor frames in a row (recovery)
  bool ref_fresh_since_clear_ = false;  // a reference accepted since the last faulty tick
  bool saw_disable_ = false;        // Recovery::EnableToggle: enable = 0 seen while safe
  bool sensor_gap_ = false;         // a sensor fault since the last recovery
  bool bus_off_ = false, tx_failing_ = false;
  int bus_off_tx_run_ = 0, bus_off_rx_ = 0;  // queued sends in a row / accepted frames since
  std::uint16_t seen_ = 0;          // fault bits since the previous status frame
  Rationality rationality_;
  bool sample_fresh_ = false;       // an accepted sensor frame since the previous tick
  bool gap_ = false;                // on_gap() since the previous tick
  std::uint16_t rational_latched_ = 0;  // kRationalityFaults set since the last enable = 0
  E2EMonitor e2e_[2];               // per Input
  WindowSum<kOverrunMaxWindow> overruns_;  // ticks with an overrun, over overrun_window
  int overrun_limit_;
  bool overran_ = false;            // an overrun since the previous tick
  TrackingMonitor tracking_;
  DriftMonitor drift_;
  bool last_supply_ = false, last_exhaust_ = false;  // the command sent on the previous tick
  WindowSum<kOverrunMaxWindow> bus_;  // bus events per tick, over bus_window
  int bus_limit_;
  std::uint8_t bus_events_ = 0;     // bus events since the previous tick (saturating)
  bool bus_latched_ = false;        // BusTrouble: until the TCU's enable = 0
};

}  // namespace clutchctl::node
