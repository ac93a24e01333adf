#include "node/supervisor.hpp"

#include <cmath>

#include "node/controller_node.hpp"

namespace clutchctl::node {

namespace fault = can::fault;

namespace {
constexpr std::uint16_t kSensorFaults =
    fault::kSensorTimeout | fault::kSensorE2E | fault::kBadPosition | fault::kBadPressure | kRationalityFaults;
constexpr std::uint16_t kReferenceFaults =
    fault::kReferenceTimeout | fault::kReferenceE2E | fault::kBadReference;
namespace esc = can::escalation;
constexpr std::uint8_t kSensorEscalation = esc::kSensorWindow | esc::kSensorSenders | esc::kSensorLoss;
constexpr std::uint8_t kReferenceEscalation = esc::kReferenceWindow | esc::kReferenceSenders | esc::kReferenceLoss;

std::uint8_t sat_u8(int v) noexcept { return static_cast<std::uint8_t>(v < 0 ? 0 : (v > 255 ? 255 : v)); }

bool in_range(double v, double lo, double hi) noexcept {
  return std::isfinite(v) && v >= lo && v <= hi;
}
}  // namespace

Supervisor::Supervisor(const ControllerNodeConfig& cfg) noexcept
    : sensor_timeout_ns_(seconds_to_ns(cfg.sensor_timeout)),
      reference_timeout_ns_(seconds_to_ns(cfg.reference_timeout)),
      e2e_error_limit_(cfg.e2e_error_limit),
      recovery_frames_(cfg.recovery_frames),
      recovery_(cfg.recovery),
      x1_meas_min_(cfg.controller.x1_meas_min),
      x1_meas_max_(cfg.controller.x1_meas_max),
      p_meas_min_(cfg.controller.p_meas_min),
      p_meas_max_(cfg.controller.p_meas_max),
      x1_ref_max_(cfg.controller.model.x1_max),
      rationality_(cfg.rationality, cfg.controller),
      e2e_{E2EMonitor(cfg.e2e.sensor), E2EMonitor(cfg.e2e.reference)},
      overruns_(cfg.escalation.overrun_window),
      overrun_limit_(cfg.escalation.overrun_limit),
      tracking_(cfg.tracking, cfg.rationality, cfg.controller),
      drift_(cfg.drift, cfg.rationality, cfg.controller),
      bus_(cfg.escalation.bus_window),
      bus_limit_(cfg.escalation.bus_limit) {}

bool Supervisor::plausible(const can::SensorFrame& f) const noexcept {
  return in_range(f.x1_m, x1_meas_min_, x1_meas_max_) && in_range(f.p_pa, p_meas_min_, p_meas_max_);
}

void Supervisor::rejected(Input in, ControllerNodeStats& st) noexcept {
  Stream& s = stream(in);
  ++s.consecutive_errors;
  if (s.errors_since_status < 255) ++s.errors_since_status;
  if (in == Input::Sensor) {
    ++st.sensor_rejected;
    seen_ |= fault::kSensorE2E;
    good_sensor_run_ = 0;
  } else {
    ++st.reference_rejected;
    seen_ |= fault::kReferenceE2E;
  }
}

// An accepted frame: the stream is alive, and (after a bus-off) the bus carries traffic again.
void Supervisor::alive(Stream& s, std::int64_t now_ns, ControllerNodeStats& st) noexcept {
  if (bus_off_) {
    saturating_inc(bus_off_rx_);
    bus_traffic_ok(st);
  }
  s.consecutive_errors = 0;
  s.have = true;
  s.last_ns = now_ns;
}

void Supervisor::accepted(const can::SensorFrame& f, std::int64_t now_ns, ControllerNodeStats& st) noexcept {
  ++st.sensor_accepted;
  alive(stream(Input::Sensor), now_ns, st);
  sample_fresh_ = true;
  // Only plausible samples count towards recovery.
  if (plausible(f))
    saturating_inc(good_sensor_run_);
  else
    good_sensor_run_ = 0;
}

void Supervisor::accepted(const can::ReferenceFrame& f, std::int64_t now_ns, ControllerNodeStats& st) noexcept {
  ++st.reference_accepted;
  alive(stream(Input::Reference), now_ns, st);
  ref_fresh_since_clear_ = true;
  if (!f.enable && safe_) saw_disable_ = true;
  if (!f.enable && rational_latched_ != 0) {
    // The acknowledgement: the history that tripped the monitors (the faulty samples, the jump
    // back to true readings) is not judged again, or it re-trips the acknowledged fault.
    rational_latched_ = 0;
    rationality_.reset();
    drift_.reset();
    tracking_.reset();
  }
  // The TCU's enable = 0 is also the explicit reset of a bus-trouble latch: its window starts
  // empty (a bus still failing latches again at bus_limit new events).
  if (!f.enable && bus_latched_) {
    bus_latched_ = false;
    bus_.reset();
  }
}

void Supervisor::on_bus_event(BusEvent e, ControllerNodeStats& st) noexcept {
  switch (e) {
    case BusEvent::ErrorPassive:
      ++st.bus_events;
      seen_ |= fault::kCanErrorPassive;
      bus_event();
      break;
    case BusEvent::BusOff:
      ++st.bus_events;
      if (!bus_off_) bus_event();
      bus_off_ = true;
      bus_off_tx_run_ = bus_off_rx_ = 0;
      seen_ |= fault::kCanBusOff;
      break;
    case BusEvent::Restarted:
      ++st.bus_events;
      bus_off_ = false;
      break;
    case BusEvent::TxFailed:
      ++st.tx_failed;
      if (!tx_failing_) bus_event();
      tx_failing_ = true;
      bus_off_tx_run_ = 0;
      seen_ |= fault::kTxFailed;
      break;
    case BusEvent::TxOk:
      tx_failing_ = false;
      if (bus_off_) {
        saturating_inc(bus_off_tx_run_);
        bus_traffic_ok(st);
      }
      break;
  }
}

// Not every way back from bus-off sends CAN_ERR_RESTARTED (`ip link set can0 down` and `up`
// does not): traffic in both directions clears it too. A queued send alone proves little
// (the TX queue accepts frames while the controller is off the bus); an accepted frame read
// after the bus-off error frame (one socket queue, in order) was received after it.
void Supervisor::bus_event() noexcept {
  if (bus_events_ < 255) ++bus_events_;
}

void Supervisor::bus_traffic_ok(ControllerNodeStats& st) noexcept {
  if (bus_off_tx_run_ >= kBusOffClearFrames && bus_off_rx_ >= kBusOffClearFrames) {
    bus_off_ = false;
    ++st.bus_off_cleared;
  }
}

std::uint16_t Supervisor::evaluate(std::int64_t now_ns, const can::SensorFrame& sample,
                                   const can::ReferenceFrame& ref, ControllerNodeStats& st) const noexcept {
  std::uint16_t a = 0;
  const Stream& sensor = stream(Input::Sensor);
  const Stream& reference = stream(Input::Reference);
  if (sensor.have) {
    const std::int64_t age = elapsed_ns(now_ns, sensor.last_ns);
    if (age > st.max_sensor_age_ns) st.max_sensor_age_ns = age;
    if (age > sensor_timeout_ns_) a |= fault::kSensorTimeout;
  } else {
    a |= fault::kSensorTimeout;
  }
  if (sensor.consecutive_errors >= e2e_error_limit_) a |= fault::kSensorE2E;
  if (sensor.have) {
    if (!in_range(sample.x1_m, x1_meas_min_, x1_meas_max_)) a |= fault::kBadPosition;
    if (!in_range(sample.p_pa, p_meas_min_, p_meas_max_)) a |= fault::kBadPressure;
  }
  if (!reference.have || elapsed_ns(now_ns, reference.last_ns) > reference_timeout_ns_)
    a |= fault::kReferenceTimeout;
  if (reference.consecutive_errors >= e2e_error_limit_) a |= fault::kReferenceE2E;
  // The target matters only while the TCU enables actuation (it may send NaN when disabled).
  if (reference.have && ref.enable && !in_range(ref.x1_ref_m, 0.0, x1_ref_max_))
    a |= fault::kBadReference;
  if (bus_off_) a |= fault::kCanBusOff;
  if (tx_failing_) a |= fault::kTxFailed;
  return a;
}

// The window monitors: a stream's E2E state machine Invalid, two senders or persistent frame
// loss, and persistent loop overruns. Each one trips; the stream's ones hold its E2E fault bit.
std::uint8_t Supervisor::escalation() const noexcept {
  std::uint8_t e = 0;
  const E2EMonitor& s = e2e_[static_cast<std::uint8_t>(Input::Sensor)];
  const E2EMonitor& r = e2e_[static_cast<std::uint8_t>(Input::Reference)];
  if (s.invalid()) e |= esc::kSensorWindow;
  if (r.invalid()) e |= esc::kReferenceWindow;
  if (s.two_senders()) e |= esc::kSensorSenders;
  if (r.two_senders()) e |= esc::kReferenceSenders;
  if (s.lossy()) e |= esc::kSensorLoss;
  if (r.lossy()) e |= esc::kReferenceLoss;
  if (overruns_.sum() >= overrun_limit_) e |= esc::kOverrun;
  if (bus_latched_) e |= esc::kBusTrouble;
  return e;
}

Verdict Supervisor::tick(std::int64_t now_ns, const can::SensorFrame& sample, const can::ReferenceFrame& ref,
                         ControllerNodeStats& st) noexcept {
  Verdict v;
  overruns_.push(overran_ ? 1 : 0);
  overran_ = false;
  bus_.push(bus_events_);
  bus_events_ = 0;
  if (bus_.sum() >= bus_limit_ && !bus_latched_) {
    bus_latched_ = true;
    ++st.bus_latches;
  }
  v.escalation = escalation();
  v.active = evaluate(now_ns, sample, ref, st);
  if (v.escalation & kSensorEscalation) v.active |= fault::kSensorE2E;
  if (v.escalation & kReferenceEscalation) v.active |= fault::kReferenceE2E;
  if (v.escalation & esc::kOverrun) v.active |= fault::kOverrun;
  if (v.escalation & esc::kBusTrouble) v.active |= fault::kCanBusOff;
  st.escalation_ever |= v.escalation;
  const E2EMonitor& s = e2e_[static_cast<std::uint8_t>(Input::Sensor)];
  const E2EMonitor& r = e2e_[static_cast<std::uint8_t>(Input::Reference)];
  st.sensor_e2e_state = static_cast<std::uint8_t>(s.state());
  st.reference_e2e_state = static_cast<std::uint8_t>(r.state());
  st.sender_conflicts = s.conflicts() + r.conflicts();
  // The rationality monitors judge only samples the other checks passed.
  const bool fresh = sample_fresh_;
  sample_fresh_ = false;
  const bool gap = gap_;
  gap_ = false;
  if ((v.active & kSensorFaults) || gap) {
    rationality_.reset();
    drift_.reset();
  } else {
    rational_latched_ |= rationality_.tick(fresh, sample.x1_m, sample.p_pa);
    if (drift_.tick(fresh, sample.x1_m, sample.p_pa) && !(rational_latched_ & fault::kModelInconsistent)) {
      rational_latched_ |= fault::kModelInconsistent;
      ++st.drift_trips;
    }
  }
  // Tracking: only while the node acts on a valid, enabled target with a trusted sample.
  if (!safe_ && !(v.active & (kSensorFaults | kReferenceFaults)) && stream(Input::Reference).have && ref.enable) {
    if (tracking_.tick(sample.x1_m, sample.p_pa, ref.x1_ref_m, last_supply_, last_exhaust_) &&
        !(rational_latched_ & fault::kModelInconsistent)) {
      rational_latched_ |= fault::kModelInconsistent;
      ++st.tracking_trips;
    }
  } else {
    tracking_.reset();
  }
  v.active |= rational_latched_;
  seen_ |= v.active;
  st.faults_ever |= seen_;
  if ((v.active & kTripFaults) || v.escalation) {
    if (!safe_) {
      safe_ = true;
      ++st.trips;
      if (v.escalation) ++st.escalation_trips;
    }
    // Recovery counts from the last faulty tick.
    if (v.active & kSensorFaults) {
      good_sensor_run_ = 0;
      sensor_gap_ = true;
    }
    ref_fresh_since_clear_ = false;
    saw_disable_ = false;
  } else if (safe_ && good_sensor_run_ >= recovery_frames_ && ref_fresh_since_clear_ &&
             (recovery_ == Recovery::Auto || (saw_disable_ && ref.enable))) {
    safe_ = false;
    ++st.recoveries;
    // After a gap in the samples the velocity filter's state is stale: start it afresh on the
    // next position rather than differentiate across the gap.
    v.restart = sensor_gap_;
    sensor_gap_ = false;
  }
  v.safe = safe_;
  v.sensor_ok = stream(Input::Sensor).have && !(v.active & kSensorFaults);
  v.reference_ok = stream(Input::Reference).have && !(v.active & kReferenceFaults);
  return v;
}

can::SupervisorFrame Supervisor::supervisor_state() const noexcept {
  const E2EMonitor& s = e2e_[static_cast<std::uint8_t>(Input::Sensor)];
  const E2EMonitor& r = e2e_[static_cast<std::uint8_t>(Input::Reference)];
  can::SupervisorFrame f;
  f.sensor_e2e_state = static_cast<std::uint8_t>(s.state());
  f.reference_e2e_state = static_cast<std::uint8_t>(r.state());
  f.escalation = escalation();
  f.sensor_ok = sat_u8(s.machine().ok_count());
  f.sensor_errors = sat_u8(s.machine().error_count());
  f.reference_ok = sat_u8(r.machine().ok_count());
  f.reference_errors = sat_u8(r.machine().error_count());
  f.overrun_ticks = sat_u8(overruns_.sum());
  f.sensor_lost = sat_u8(s.lost());
  return f;
}

FaultReport Supervisor::take_report() noexcept {
  FaultReport r;
  r.seen = seen_;
  r.sensor_rx_errors = stream(Input::Sensor).errors_since_status;
  r.reference_rx_errors = stream(Input::Reference).errors_since_status;
  seen_ = 0;
  for (Stream& s : streams_) s.errors_since_status = 0;
  return r;
}

}  // namespace clutchctl::node
