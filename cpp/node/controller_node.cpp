#include "node/controller_node.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace clutchctl::node {

namespace fault = can::fault;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

int type_index(ControllerType t) noexcept { return static_cast<int>(t) - 1; }

// No controller output this tick (a gap tick): law off, no reason, diagnostics unknown.
ControllerOutput no_output() noexcept {
  ControllerOutput o;
  o.x2_hat = o.x3 = o.x3_err = o.z1 = o.z2 = o.z3 = o.V1 = o.V2 = o.s = kNaN;
  return o;
}

// Numbers the frame with `counter` (then advanced) and encodes it under `id`.
template <class Frame>
TxFrame numbered(std::uint32_t id, Frame f, std::uint8_t& counter, can::E2EProfile profile) noexcept {
  f.counter = counter;
  counter = can::next_counter(counter);
  TxFrame out;
  out.id = id;
  can::encode(f, out.data, profile);
  return out;
}

const ControllerNodeConfig& checked(const ControllerNodeConfig& c) {
  const std::string e = c.validate();
  if (!e.empty()) throw std::invalid_argument(e);
  return c;
}
}  // namespace

const char* to_string(RxResult r) noexcept {
  switch (r) {
    case RxResult::Accepted: return "accepted";
    case RxResult::Ignored: return "ignored";
    case RxResult::BadDlc: return "bad_dlc";
    case RxResult::BadCrc: return "bad_crc";
    case RxResult::BadCounter: return "bad_counter";
    case RxResult::OutOfRange: return "out_of_range";
    case RxResult::AuthPending: return "auth_pending";
    case RxResult::Unauthenticated: return "unauthenticated";
  }
  return "?";
}

// checked() first (in the state base, built before any member): everything is built from a
// validated configuration (a NaN or huge timeout must not reach the float -> int64 conversion of
// seconds_to_ns).
namespace detail {
ControllerNodeState::ControllerNodeState(const ControllerNodeConfig& cfg)
    : active_(type_index(cfg.controller.type)),
      guard_(cfg.controller.timing, cfg.controller.period),
      supervisor_(cfg),
      counter_{can::CounterTracker(static_cast<std::uint8_t>(cfg.sensor_max_delta)),
               can::CounterTracker(static_cast<std::uint8_t>(cfg.reference_max_delta))} {
  guard_.reset();
  sample_ = can::SensorFrame{kNaN, kNaN, can::kCounterInvalid};
  ref_ = can::ReferenceFrame{kNaN, false, can::TypeCode::Unspecified, can::kCounterInvalid};
}
}  // namespace detail

ControllerNode::ControllerNode(const ControllerNodeConfig& cfg)
    : detail::ControllerNodeState(checked(cfg)),
      cfg_(cfg),
      ctrl_{Controller(with_type(cfg.controller, kNodeTypes[0])), Controller(with_type(cfg.controller, kNodeTypes[1])),
            Controller(with_type(cfg.controller, kNodeTypes[2])), Controller(with_type(cfg.controller, kNodeTypes[3])),
            Controller(with_type(cfg.controller, kNodeTypes[4])), Controller(with_type(cfg.controller, kNodeTypes[5]))} {}

ControllerNode::ControllerNode(const ControllerNodeConfig& cfg, can::secoc::Mac& mac,
                               std::uint64_t freshness_start, std::uint64_t reference)
    : ControllerNode(cfg) {
  mac_ = &mac;
  secoc_rx_[static_cast<int>(Input::Sensor)] = can::secoc::Receiver(can::kSensorDataId, reference);
  secoc_rx_[static_cast<int>(Input::Reference)] = can::secoc::Receiver(can::kReferenceDataId, reference);
  secoc_tx_ = can::secoc::Sender(freshness_start);
}

can::TypeCode ControllerNode::to_code(ControllerType t) noexcept {
  return static_cast<can::TypeCode>(static_cast<std::uint8_t>(t));
}

can::TypeCode ControllerNode::active_type() const noexcept {
  return to_code(ctrl_[static_cast<std::size_t>(active_)].params().type);
}

LoadEstimate ControllerNode::load_estimate() const noexcept {
  return robust().load_estimate(std::isfinite(ref_.x1_ref_m) ? ref_.x1_ref_m : 0.0);
}

void ControllerNode::set_load_estimate(const LoadEstimate& L) noexcept { ctrl_[kRobust].set_load_estimate(L); }

void ControllerNode::retune(const ControllerParams& p) noexcept {
  cfg_.controller = p;
  for (Controller& c : ctrl_) {
    ControllerParams q = p;
    q.type = c.params().type;
    c.retune(q);
  }
}

void ControllerNode::mirror(const ControllerNode& live) noexcept {
  // The state base whole; of the controllers the one the tick runs and one it may switch to.
  const auto copy = [&](int i) {
    ctrl_[static_cast<std::size_t>(i)].mirror(live.ctrl_[static_cast<std::size_t>(i)]);
  };
  copy(live.active_);
  if (live.ref_.type_request != can::TypeCode::Unspecified) {
    const int want = static_cast<int>(live.ref_.type_request) - 1;  // the decoder admits 1..6 only
    if (want != live.active_) copy(want);
  }
  static_cast<detail::ControllerNodeState&>(*this) = live;
}

void ControllerNode::restart(Controller& c) noexcept {
  const LoadEstimate L = c.load_estimate(0.0);
  c.reset();
  if (c.params().type == ControllerType::Robust) c.set_load_estimate(L);
}

template <class Frame>
RxResult ControllerNode::receive(Input in, const std::uint8_t d[8], std::uint8_t dlc, std::int64_t now_ns,
                                 Frame& latest) noexcept {
  Frame f;
  RxResult r = rx_result(can::decode(d, dlc, f, cfg_.e2e.profile));
  const bool intact = r == RxResult::Accepted;
  const can::CounterStatus cs =
      intact ? counter_[static_cast<std::uint8_t>(in)].update(f.counter) : can::CounterStatus::Invalid;
  if (intact && !can::counter_accepted(cs)) r = RxResult::BadCounter;
  supervisor_.e2e_checked(in, intact, cs, d);  // the windows over the stream (node/e2e.hpp)
  if (r != RxResult::Accepted) {
    supervisor_.rejected(in, stats_);
    return r;
  }
  supervisor_.accepted(f, now_ns, stats_);
  latest = f;
  return r;
}

RxResult ControllerNode::on_frame(std::uint32_t can_id, const std::uint8_t* data, std::uint8_t dlc,
                                  std::int64_t now_ns) noexcept {
  std::uint8_t d[8];
  copy_payload(data, dlc, d);
  if (mac_ != nullptr) return authenticated(can_id, d, dlc, now_ns);
  return dispatch(can_id, d, dlc, now_ns);
}

RxResult ControllerNode::dispatch(std::uint32_t can_id, const std::uint8_t d[8], std::uint8_t dlc,
                                  std::int64_t now_ns) noexcept {
  if (can_id == cfg_.ids.sensor) {
    const RxResult r = receive(Input::Sensor, d, dlc, now_ns, sample_);
    if (r == RxResult::Accepted) fresh_sample_ = true;
    return r;
  }
  if (can_id == cfg_.ids.reference) return receive(Input::Reference, d, dlc, now_ns, ref_);
  return RxResult::Ignored;
}

// A data frame waits; its authentication frame releases it to the E2E path or refuses it. So a
// forger without the key never reaches the counter state, the two-sender and loss monitors or
// the sample; every refusal counts as a rejected frame of that input, and a failed
// authentication frame as an erroneous frame in its E2E window (docs/SAFETY.md, "SecOC and E2E").
RxResult ControllerNode::authenticated(std::uint32_t can_id, const std::uint8_t d[8], std::uint8_t dlc,
                                       std::int64_t now_ns) noexcept {
  const bool sensor = can_id == cfg_.ids.sensor || can_id == cfg_.ids.sensor_auth;
  if (!sensor && can_id != cfg_.ids.reference && can_id != cfg_.ids.reference_auth) return RxResult::Ignored;
  const Input in = sensor ? Input::Sensor : Input::Reference;
  can::secoc::Receiver& rx = secoc_rx_[static_cast<int>(in)];
  if (can_id == cfg_.ids.sensor || can_id == cfg_.ids.reference) {
    if (rx.hold(d, dlc)) refused(in, can::secoc::Verdict::Unpaired, d);
    return RxResult::AuthPending;
  }
  std::uint8_t m[8];
  std::uint8_t mdlc = 0;
  const can::secoc::Verdict v = rx.verify(*mac_, d, dlc, m, mdlc);
  if (v != can::secoc::Verdict::Ok) {
    refused(in, v, d);
    return RxResult::Unauthenticated;
  }
  ++stats_.secoc_authenticated;
  return dispatch(sensor ? cfg_.ids.sensor : cfg_.ids.reference, m, mdlc, now_ns);
}

void ControllerNode::refused(Input in, can::secoc::Verdict v, const std::uint8_t d[8]) noexcept {
  if (v == can::secoc::Verdict::Replayed) ++stats_.secoc_replayed;
  else if (v == can::secoc::Verdict::Unpaired) ++stats_.secoc_unpaired;
  else ++stats_.secoc_bad_mac;
  // An authentication frame that arrived and failed is not intact, like a frame with a bad CRC:
  // an Error in the E2E window (no loss, no two-sender evidence). A data frame that never got
  // its authentication frame is no frame to E2E: if it was genuine, the next authenticated
  // frame's counter gap counts it as lost (the loss monitor), as if the bus had dropped it.
  if (v != can::secoc::Verdict::Unpaired) supervisor_.e2e_checked(in, false, can::CounterStatus::Invalid, d);
  supervisor_.rejected(in, stats_);
}

bool ControllerNode::authenticate(const TxFrame& f, TxFrame& auth) noexcept {
  if (mac_ == nullptr) return false;
  auth.id = cfg_.ids.valve_cmd_auth;
  auth.dlc = can::secoc::kAuthDlc;
  return secoc_tx_.sign(*mac_, can::kValveCmdDataId, f.data, f.dlc, auth.data);
}

void ControllerNode::on_bus_event(BusEvent e) noexcept { supervisor_.on_bus_event(e, stats_); }

void ControllerNode::on_timing(std::int64_t lateness_ns, std::uint64_t overruns_total) noexcept {
  if (lateness_ns > max_late_ns_) max_late_ns_ = lateness_ns;
  if (overruns_total > overruns_) {
    supervisor_.note(fault::kOverrun);
    supervisor_.on_overrun();
    overruns_ = overruns_total;
    gap_pending_ = true;
    supervisor_.on_gap();
  }
}

void ControllerNode::on_rx_backlog() noexcept {
  gap_pending_ = true;
  supervisor_.on_gap();
}

ValveCommand ControllerNode::safe_command() noexcept {
  if (cfg_.safe_state == SafeState::Hold) return guard_.force_closed();
  // Exhaust: the supply closes at once (never wait out its minimum on time with the clutch in
  // doubt); the exhaust opens as soon as the changeover and opening limits allow.
  if (last_.cmd.supply) return guard_.force_closed();
  return guard_.apply(ValveCommand{false, true});
}

TxFrame ControllerNode::valve_frame(ValveCommand c) noexcept {
  return numbered(cfg_.ids.valve_cmd, can::ValveCmdFrame{c.supply, c.exhaust, 0}, valve_counter_, cfg_.e2e.profile);
}

TxFrame ControllerNode::status_frame(const ControllerTick& t) noexcept {
  can::StatusFrame s;
  s.law = static_cast<can::LawCode>(static_cast<std::uint8_t>(t.ctrl.law));
  s.enabled = t.enabled && !t.safe;
  s.timing_limited = t.ctrl.timing_limited || (t.enabled && !t.safe && !(t.cmd == t.ctrl.cmd));
  s.off_reason = static_cast<can::OffReasonCode>(static_cast<std::uint8_t>(t.ctrl.reason));
  s.controller_type = active_type();
  const FaultReport report = supervisor_.take_report();
  s.faults = report.seen;
  s.overruns = overruns_ > 255 ? std::uint8_t{255} : static_cast<std::uint8_t>(overruns_);
  s.max_lateness_s = static_cast<double>(max_late_ns_) * 1e-9;
  s.sensor_rx_errors = report.sensor_rx_errors;
  s.reference_rx_errors = report.reference_rx_errors;
  max_late_ns_ = 0;
  return numbered(cfg_.ids.status, s, status_counter_, cfg_.e2e.profile);
}

TxFrame ControllerNode::load_frame(const ControllerTick& t) noexcept {
  const LoadEstimate L = load_estimate();
  can::LoadEstimateFrame e;
  e.mode = static_cast<can::RobustModeCode>(static_cast<std::uint8_t>(t.ctrl.mode));
  e.updates = L.updates > 15 ? std::uint8_t{15} : static_cast<std::uint8_t>(L.updates < 0 ? 0 : L.updates);
  e.Kl_n = L.Kl;
  e.Ml_n_per_m = L.Ml;
  e.Ll_per_m = L.Ll;
  e.Fc_n = L.Fc;
  e.p_eq_std_pa = L.p_std;
  return numbered(cfg_.ids.load_estimate, e, load_counter_, cfg_.e2e.profile);
}

TxFrame ControllerNode::supervisor_frame() noexcept {
  return numbered(cfg_.ids.supervisor, supervisor_.supervisor_state(), supervisor_counter_, cfg_.e2e.profile);
}

// The supervisor judges the inputs, the command step decides the valves on its verdict, the
// frame step encodes what is sent.
ControllerTick ControllerNode::tick(std::int64_t now_ns) noexcept {
  ++stats_.ticks;
  const Verdict v = supervisor_.tick(now_ns, sample_, ref_, stats_);
  ControllerTick t = command_step(v);
  supervisor_.on_command(t.cmd.supply, t.cmd.exhaust);
  frame_step(t);
  last_ = t;
  return t;
}

// A reference's controller request takes effect at the next tick; the new controller starts
// afresh (its velocity filter primes on the next position).
void ControllerNode::select_controller(const Verdict& v) noexcept {
  if (v.reference_ok && ref_.type_request != can::TypeCode::Unspecified) {
    const int want = static_cast<int>(ref_.type_request) - 1;  // the decoder admits 1..6 only
    if (want != active_) {
      active_ = want;
      restart(controller());
    }
  }
}

ControllerTick ControllerNode::command_step(const Verdict& v) noexcept {
  const bool fresh = fresh_sample_;
  fresh_sample_ = false;
  if (fresh) {
    stale_run_ = 0;
  } else {
    ++stats_.stale_ticks;
    saturating_inc(stale_run_);
  }
  const bool gap = gap_pending_;
  gap_pending_ = false;

  if (v.restart) restart(controller());
  select_controller(v);

  const bool enabled = v.reference_ok && ref_.enable;
  // A trusted stream that skipped this period: for stale_hold_ticks ticks the controller does
  // not run and the last command stands (one late frame is common between two free-running
  // 1 ms loops); after that it runs on "no sample" and closes. Never on the old sample again:
  // its velocity filter would read the repeated position as a stop.
  const bool hold = !fresh && v.sensor_ok && stale_run_ <= cfg_.stale_hold_ticks;
  Controller& c = controller();
  if (active_ == static_cast<int>(kRobust)) ++stats_.robust_ticks;
  ControllerTick t;
  if (gap) {
    // The loop missed periods or could not read every frame: the sample just read does not
    // follow the previous one by one period. Restart the controller (its filter primes at
    // rest on the next sample instead of differentiating across the gap) and close this tick.
    restart(c);
    t.ctrl = no_output();
    ++stats_.gap_ticks;
  } else if (hold) {
    t.ctrl = last_.ctrl;
  } else {
    ControllerInput in;
    // Untrusted or missing inputs go in as NaN: the controller refuses them, closes its valves,
    // keeps its timing running and leaves its velocity filter as it is (restarting it after
    // more than two missing samples); a withheld reference keeps the filter running.
    const bool use_sample = v.sensor_ok && fresh;
    in.x1 = use_sample ? sample_.x1_m : kNaN;
    in.p = use_sample ? sample_.p_pa : kNaN;
    in.x1_ref = (enabled && !v.safe) ? ref_.x1_ref_m : kNaN;
    t.ctrl = c.step(in);
    if (v.sensor_ok && (!fresh || std::isnan(in.x1_ref))) t.ctrl.reason = OffReason::None;  // withheld by us
  }
  if (v.safe) {
    t.cmd = safe_command();
    ++stats_.safe_ticks;
  } else if (!enabled || gap) {
    t.cmd = guard_.force_closed();
  } else if (fresh) {
    t.cmd = guard_.apply(t.ctrl.cmd);
  } else if (hold) {
    t.cmd = guard_.apply(last_.cmd);  // what was sent, within the limits
    ++stats_.stale_held;
  } else {
    // Closing through the limiter: a late sample is no fault, so minimum on times still hold.
    t.cmd = guard_.apply(ValveCommand{});
    ++stats_.stale_closed;
  }
  t.safe = v.safe;
  t.enabled = enabled;
  t.active = v.active;
  return t;
}

void ControllerNode::frame_step(ControllerTick& t) noexcept {
  t.valve = valve_frame(t.cmd);
  t.has_valve_auth = authenticate(t.valve, t.valve_auth);
  if (++status_phase_ >= cfg_.status_every) {
    status_phase_ = 0;
    t.has_status = true;
    t.status = status_frame(t);
    t.supervisor = supervisor_frame();
    if (active_ == static_cast<int>(kRobust)) {
      t.has_load = true;
      t.load = load_frame(t);
    }
  }
}

TxFrame ControllerNode::shutdown_frame() noexcept {
  const ValveCommand c = guard_.force_closed();
  last_.cmd = c;
  return valve_frame(c);
}

}  // namespace clutchctl::node
