// The deploy controller node: CAN frames in, the controller tick, CAN frames out, with the
// fail-safe logic of docs/DEPLOY.md. Pure: no OS, no clock (times come in as arguments), so the
// very same object runs in clutchd over SocketCAN, in Python over python-can, and in tests.
// Three parts: the frame step (decode and E2E-check what arrives, encode what is sent), the
// safety supervisor (node/supervisor.hpp: faults, safe state, recovery, bus-off) and the
// command step (the controller, or the held or closed command, on the supervisor's verdict).
//
// Per 1 ms period the runner calls, in this order:
//   on_timing(lateness, overruns)      the loop's own timing
//   on_frame(...) / on_bus_event(...)  for every frame and bus event read this period
//   on_rx_backlog()                    if the loop could not read every pending frame
//   tick(now)                          -> the valve command frame (always), the status frame
//                                         and (controller IV) the load estimate frame
//   on_bus_event(TxOk | TxFailed)      the result of writing the valve command
// All of these are real-time safe: no allocation, no locks, no throw.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "can/frames.hpp"
#include "controller/controller.hpp"
#include "controller/valve_timing.hpp"
#include "node/node_common.hpp"
#include "node/node_config.hpp"
#include "node/supervisor.hpp"

namespace clutchctl::node {

struct ControllerTick {
  TxFrame valve;                  // send every tick
  TxFrame status;                 // send when has_status
  bool has_status = false;
  TxFrame load;                   // send when has_load: with the status, while IV is active
  bool has_load = false;
  TxFrame valve_auth;             // SecOC: send right after `valve` when has_valve_auth
  bool has_valve_auth = false;
  TxFrame supervisor;             // send when has_status: the supervisor's state, with the status
  ValveCommand cmd;               // what `valve` says
  ControllerOutput ctrl;          // the controller's own output of this tick (a held tick:
                                  // the previous one; a gap tick: law Off, diagnostics NaN)
  bool safe = false;              // the node is in its safe state
  bool enabled = false;           // a valid reference with enable = 1 is in force
  std::uint16_t active = 0;       // fault conditions present now (fault:: bits)
};

// Counters for the daemon's summary and for tests (since construction).
struct ControllerNodeStats {
  std::uint64_t ticks = 0;
  std::uint64_t sensor_accepted = 0, sensor_rejected = 0;
  std::uint64_t reference_accepted = 0, reference_rejected = 0;
  std::uint64_t stale_ticks = 0;       // ticks without a new sensor sample
  std::uint64_t stale_held = 0;        // of those, acting ticks that held the last command
  std::uint64_t stale_closed = 0;      // of those, acting ticks that closed (past the hold)
  std::uint64_t gap_ticks = 0;         // ticks closed after a loop overrun or read backlog
  std::uint64_t bus_off_cleared = 0;   // bus-offs cleared by traffic (not CAN_ERR_RESTARTED)
  std::uint64_t safe_ticks = 0;        // ticks spent in the safe state
  std::uint64_t trips = 0;             // entries into the safe state
  std::uint64_t recoveries = 0;
  std::uint64_t tx_failed = 0;
  std::uint64_t bus_events = 0;        // error frames reported
  std::uint64_t robust_ticks = 0;      // ticks with controller IV active
  std::uint16_t faults_ever = 0;       // every fault bit seen since start
  std::uint8_t escalation_ever = 0;    // every can::escalation:: bit seen since start
  std::uint64_t escalation_trips = 0;  // of the trips, those with an escalation monitor holding
  std::uint8_t sensor_e2e_state = 0;   // E2EState of each stream at the latest tick
  std::uint8_t reference_e2e_state = 0;
  std::uint64_t sender_conflicts = 0;  // frames that were two-sender evidence (both streams)
  // The long-horizon monitors (node/tracking.hpp), each counted when it set ModelInconsistent,
  // and the bus-trouble latches (safety.escalation.bus_*).
  std::uint64_t tracking_trips = 0, drift_trips = 0, bus_latches = 0;
  // Largest age of the latest accepted sensor sample at a tick [ns, node time]: how close the
  // stream came to sensor_timeout (bus silence, kernel delivery and this loop's lateness).
  std::int64_t max_sensor_age_ns = 0;
  // SecOC (with a key only): frames released to the E2E checks, and the ones refused, by reason
  // (each refusal also counts as a rejected frame of its input).
  std::uint64_t secoc_authenticated = 0;
  std::uint64_t secoc_bad_mac = 0, secoc_replayed = 0, secoc_unpaired = 0;
};

namespace detail {
// Everything of a ControllerNode that its ticks change, apart from the controllers: what the
// warm-up's mirror copies (ControllerNode::mirror). The node's base, so that these are the
// node's own members and a member added here cannot be left out of the mirror.
struct ControllerNodeState {
  explicit ControllerNodeState(const ControllerNodeConfig& cfg);

  int active_ = 2;                  // index into ControllerNode::ctrl_
  ValveTiming guard_;               // the last word on what is sent (same limits)
  Supervisor supervisor_;

  can::CounterTracker counter_[2];  // per Input: the E2E counter check
  can::SensorFrame sample_{};
  bool fresh_sample_ = false;       // a sample arrived since the previous tick
  int stale_run_ = 0;               // ticks in a row without one (saturating)
  bool gap_pending_ = false;        // the next tick follows an overrun or a read backlog
  can::ReferenceFrame ref_{};

  std::int64_t max_late_ns_ = 0;    // since the previous status frame
  std::uint64_t overruns_ = 0;
  int status_phase_ = 0;
  std::uint8_t valve_counter_ = 0, status_counter_ = 0, load_counter_ = 0, supervisor_counter_ = 0;
  ControllerTick last_{};
  ControllerNodeStats stats_;
  can::secoc::Mac* mac_ = nullptr;     // SecOC's key (null: frames are not authenticated)
  can::secoc::Receiver secoc_rx_[2];   // per Input
  can::secoc::Sender secoc_tx_;        // the valve commands
};
}  // namespace detail

class ControllerNode : private detail::ControllerNodeState {
 public:
  // Throws std::invalid_argument with validate()'s message (configure time), before any
  // member is built from the configuration.
  explicit ControllerNode(const ControllerNodeConfig& cfg);
  // With SecOC (docs/SAFETY.md): sensor and reference frames count only with a valid
  // authentication frame, and every valve command gets one (ControllerTick::valve_auth). `mac`
  // (keyed, outliving the node) is used on the 1 ms path; `freshness_start` is the first
  // freshness value of the valve commands, `reference` where the receivers' reconstruction
  // starts (secoc::Receiver).
  ControllerNode(const ControllerNodeConfig& cfg, can::secoc::Mac& mac, std::uint64_t freshness_start,
                 std::uint64_t reference);

  RxResult on_frame(std::uint32_t can_id, const std::uint8_t* data, std::uint8_t dlc,
                    std::int64_t now_ns) noexcept;
  void on_bus_event(BusEvent e) noexcept;
  // overruns_total above the previous call's: the loop missed periods, so the samples of
  // this period do not follow the last one by one period. The next tick is a gap tick: the
  // controller restarts (its velocity filter primes on the next sample) and both valves
  // close for that tick.
  void on_timing(std::int64_t lateness_ns, std::uint64_t overruns_total) noexcept;
  // The loop hit its read cap with frames still queued: the newest sample may be unread, so
  // the next tick is a gap tick as after an overrun.
  void on_rx_backlog() noexcept;
  ControllerTick tick(std::int64_t now_ns) noexcept;
  // The frame to send before exiting (SIGTERM, SIGINT, end of --duration): both valves closed,
  // whatever safe_state says, because that is also what the valve driver does when our frames
  // stop; sending it first means the valves see one transition, not two. Advances the counter.
  TxFrame shutdown_frame() noexcept;
  // With SecOC: the authentication frame of `f` (a valve command just made) into `auth`;
  // false without SecOC or if the MAC failed (then the driver drops the command: valves close).
  bool authenticate(const TxFrame& f, TxFrame& auth) noexcept;
  bool secured() const noexcept { return mac_ != nullptr; }

  // The loop's warm-up (runtime/loop.hpp, rt.warm_us) runs this on a COPY of the node just
  // before the deadline: the latest sample taken as new and the tick run, the result dropped,
  // so that the real tick finds its code and data in the caches. It advances the node like a
  // real tick does: never call it on the live node.
  ControllerTick rehearse(std::int64_t now_ns) noexcept {
    fresh_sample_ = true;
    return tick(now_ns);
  }
  // The warm-up's copy: everything the next tick reads or writes from `live`, a node built from
  // the same configuration (a copy of it, at configure time), except what it does not need: the
  // configuration and the controllers that are neither active nor requested by the reference
  // (their state stays as it was). A rehearsal on the mirror runs the live node's next tick as a
  // full copy would. Real-time safe: fixed-size state, no allocation.
  void mirror(const ControllerNode& live) noexcept;

  const ControllerNodeConfig& config() const noexcept { return cfg_; }
  const ControllerNodeStats& stats() const noexcept { return stats_; }
  bool safe() const noexcept { return supervisor_.safe(); }
  const Rationality& rationality() const noexcept { return supervisor_.rationality(); }
  const TrackingMonitor& tracking() const noexcept { return supervisor_.tracking(); }
  const DriftMonitor& drift() const noexcept { return supervisor_.drift(); }
  // The supervisor's state now (what the next supervisor frame carries, counter aside).
  can::SupervisorFrame supervisor_state() const noexcept { return supervisor_.supervisor_state(); }
  const E2EMonitor& e2e(Input in) const noexcept { return supervisor_.e2e(in); }
  can::TypeCode active_type() const noexcept;
  // Controller IV's load estimate (p_std at the latest reference), whichever controller is
  // active; and a saved one to start from (clutchd's state file, RobustCore::set_load). A
  // restart of IV (gap tick, recovery, type switch) keeps the estimate: the clutch did not
  // change because the loop missed a period.
  LoadEstimate load_estimate() const noexcept;
  void set_load_estimate(const LoadEstimate& L) noexcept;
  // XCP (node/xcp.hpp): the latest accepted sample and reference, and calibration between
  // ticks: `p` (validated, only live-safe fields changed) replaces the controller parameters of
  // all six controllers, each keeping its own type. Real-time safe.
  const can::SensorFrame& sample() const noexcept { return sample_; }
  const can::ReferenceFrame& reference() const noexcept { return ref_; }
  void retune(const ControllerParams& p) noexcept;

 private:
  // The E2E receive path of a data frame (SecOC: once it is authenticated).
  RxResult dispatch(std::uint32_t can_id, const std::uint8_t d[8], std::uint8_t dlc, std::int64_t now_ns) noexcept;
  // SecOC in front of dispatch: holds data frames, verifies authentication frames.
  RxResult authenticated(std::uint32_t can_id, const std::uint8_t d[8], std::uint8_t dlc,
                         std::int64_t now_ns) noexcept;
  // A refusal counted by reason, as a rejected frame, and (a failed MAC or a replay) as an
  // Error in the stream's E2E window.
  void refused(Input in, can::secoc::Verdict v, const std::uint8_t d[8]) noexcept;
  // The frame step of one input: decode, the E2E check (CRC, counter), the supervisor told of
  // the outcome; an accepted frame replaces `latest`.
  template <class Frame>
  RxResult receive(Input in, const std::uint8_t d[8], std::uint8_t dlc, std::int64_t now_ns,
                   Frame& latest) noexcept;
  // The command step: the controller (or the held or closed command) on the verdict.
  ControllerTick command_step(const Verdict& v) noexcept;
  void select_controller(const Verdict& v) noexcept;  // the reference's type request
  // The frame step of the output: the valve command frame, and the status frame when due.
  void frame_step(ControllerTick& t) noexcept;
  ValveCommand safe_command() noexcept;
  TxFrame valve_frame(ValveCommand c) noexcept;
  TxFrame status_frame(const ControllerTick& t) noexcept;
  TxFrame load_frame(const ControllerTick& t) noexcept;
  TxFrame supervisor_frame() noexcept;
  Controller& controller() noexcept { return ctrl_[static_cast<std::size_t>(active_)]; }
  const Controller& robust() const noexcept { return ctrl_[kRobust]; }
  void restart(Controller& c) noexcept;  // reset, IV's load estimate kept
  static can::TypeCode to_code(ControllerType t) noexcept;

  static constexpr std::size_t kRobust = 3;  // index of IV in ctrl_
  ControllerNodeConfig cfg_;
  // I, II, III, IV, PID, SMC (index = ControllerType - 1), built at configure time from the one
  // configuration, so that a type request can switch between them.
  std::array<Controller, 6> ctrl_;
};

}  // namespace clutchctl::node
