#include "node/plant_node.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace clutchctl::node {

const char* to_string(PlantFaultKind k) noexcept {
  switch (k) {
    case PlantFaultKind::SupplyStuckOpen: return "supply-stuck-open";
    case PlantFaultKind::SupplyStuckClosed: return "supply-stuck-closed";
    case PlantFaultKind::ExhaustStuckOpen: return "exhaust-stuck-open";
    case PlantFaultKind::ExhaustStuckClosed: return "exhaust-stuck-closed";
    case PlantFaultKind::SupplyLoss: return "supply-loss";
    case PlantFaultKind::PositionFrozen: return "position-frozen";
    case PlantFaultKind::PressureFrozen: return "pressure-frozen";
    case PlantFaultKind::PositionJump: return "position-jump";
    case PlantFaultKind::PressureJump: return "pressure-jump";
    case PlantFaultKind::PositionOffset: return "position-offset";
    case PlantFaultKind::PressureOffset: return "pressure-offset";
    case PlantFaultKind::PositionNoise: return "position-noise";
    case PlantFaultKind::PressureNoise: return "pressure-noise";
    case PlantFaultKind::SensorSilent: return "sensor-silent";
    case PlantFaultKind::CrcError: return "crc";
    case PlantFaultKind::CounterError: return "counter";
    case PlantFaultKind::ForgedSender: return "forged-sender";
    case PlantFaultKind::PositionDrift: return "position-drift";
    case PlantFaultKind::PressureDrift: return "pressure-drift";
  }
  return "?";
}

FaultValueUnit fault_value_unit(PlantFaultKind k) noexcept {
  switch (k) {
    case PlantFaultKind::SupplyLoss: return {"bar", 1e5, 0.0, 20.0};
    case PlantFaultKind::PositionOffset: return {"mm", 1e-3, -30.0, 30.0};
    case PlantFaultKind::PressureOffset: return {"bar", 1e5, -20.0, 20.0};
    case PlantFaultKind::PositionNoise: return {"mm", 1e-3, 0.0, 30.0};
    case PlantFaultKind::PressureNoise: return {"bar", 1e5, 0.0, 20.0};
    case PlantFaultKind::CrcError:
    case PlantFaultKind::CounterError: return {"fraction", 1.0, 0.0, 1.0};
    case PlantFaultKind::PositionDrift: return {"mm/s", 1e-3, -100.0, 100.0};
    case PlantFaultKind::PressureDrift: return {"bar/s", 1e5, -100.0, 100.0};
    default: return {"", 1.0, 0.0, 0.0};
  }
}

std::string PlantNodeConfig::validate() const {
  std::string e = plant.validate();
  if (!e.empty()) return "plant." + e;
  if (!(std::isfinite(valve_timeout) && valve_timeout >= plant.period && valve_timeout <= 10.0))
    return "valve_timeout must be between one period and 10 s";
  if (valve_max_delta < 1 || valve_max_delta > can::kCounterMax) return "valve_max_delta must be in 1..14";
  for (const PlantFault& f : faults)
    if (!(std::isfinite(f.start) && f.start >= 0.0 && f.duration > 0.0) || static_cast<int>(f.kind) >= kPlantFaultKinds)
      return std::string("faults: ") + to_string(f.kind) + " needs an onset >= 0 and a positive duration";
  const std::uint32_t id[] = {ids.sensor, ids.valve_cmd, ids.sensor_auth, ids.valve_cmd_auth};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < i; ++j)
      if (id[i] > 0x7FFu || id[i] == id[j])
        return "sensor and valve command IDs (and their SecOC authentication IDs) must be distinct standard "
               "11-bit identifiers";
  return {};
}

namespace {
const PlantNodeConfig& checked(const PlantNodeConfig& c) {
  const std::string e = c.validate();
  if (!e.empty()) throw std::invalid_argument(e);
  return c;
}
}  // namespace

PlantNode::PlantNode(const PlantNodeConfig& cfg)
    : cfg_(checked(cfg)),
      plant_(cfg.plant),
      counter_(static_cast<std::uint8_t>(cfg.valve_max_delta)),
      timeout_ns_(seconds_to_ns(cfg.valve_timeout)),
      fault_rng_(cfg.fault_seed) {}

PlantNode::PlantNode(const PlantNodeConfig& cfg, can::secoc::Mac& mac, std::uint64_t freshness_start,
                     std::uint64_t reference)
    : PlantNode(cfg) {
  mac_ = &mac;
  secoc_rx_ = can::secoc::Receiver(can::kValveCmdDataId, reference);
  secoc_tx_ = can::secoc::Sender(freshness_start);
}

RxResult PlantNode::on_frame(std::uint32_t can_id, const std::uint8_t* data, std::uint8_t dlc,
                             std::int64_t now_ns) noexcept {
  std::uint8_t d[8];
  copy_payload(data, dlc, d);
  if (mac_ == nullptr) return can_id == cfg_.ids.valve_cmd ? take_command(d, dlc, now_ns) : RxResult::Ignored;
  // SecOC: the command waits for its authentication frame (as in ControllerNode).
  if (can_id == cfg_.ids.valve_cmd) {
    if (secoc_rx_.hold(d, dlc)) {
      ++stats_.secoc_refused;
      ++stats_.cmd_rejected;
    }
    return RxResult::AuthPending;
  }
  if (can_id != cfg_.ids.valve_cmd_auth) return RxResult::Ignored;
  std::uint8_t m[8];
  std::uint8_t mdlc = 0;
  if (secoc_rx_.verify(*mac_, d, dlc, m, mdlc) != can::secoc::Verdict::Ok) {
    ++stats_.secoc_refused;
    ++stats_.cmd_rejected;
    return RxResult::Unauthenticated;
  }
  ++stats_.secoc_authenticated;
  return take_command(m, mdlc, now_ns);
}

RxResult PlantNode::take_command(const std::uint8_t d[8], std::uint8_t dlc, std::int64_t now_ns) noexcept {
  can::ValveCmdFrame f;
  RxResult r = rx_result(can::decode(d, dlc, f, cfg_.e2e_profile));
  if (r == RxResult::Accepted && !can::counter_accepted(counter_.update(f.counter)))
    r = RxResult::BadCounter;
  if (r != RxResult::Accepted) {
    ++stats_.cmd_rejected;
    return r;  // keep the previous command until it times out
  }
  ++stats_.cmd_accepted;
  cmd_ = ValveCommand{f.supply, f.exhaust};
  cmd_ns_ = now_ns;
  have_cmd_ = true;
  if (log_n_ < kCmdLog) log_[log_n_++] = Timed{cmd_, now_ns, true};
  return r;
}

TxFrame PlantNode::tick(std::int64_t now_ns, int periods) noexcept {
  ++stats_.ticks;
  if (periods < 0) periods = 0;
  if (periods > kMaxCatchUpPeriods) {
    stats_.skipped_periods += std::uint64_t(periods - kMaxCatchUpPeriods);
    periods = kMaxCatchUpPeriods;
  }
  // The last period runs on the latest command; periods caught up after a stall of this loop
  // run on the command in force at their end (by the commands' receive times), as the valves
  // saw them, not on the latest one for all of them.
  const std::int64_t period_ns = seconds_to_ns(cfg_.plant.period);
  for (int i = 0; i < periods; ++i) {
    const std::int64_t end = now_ns - std::int64_t(periods - 1 - i) * period_ns;
    Timed c = in_force_;
    for (int j = 0; j < log_n_ && elapsed_ns(end, log_[j].at) >= 0; ++j) c = log_[j];
    if (i == periods - 1) c = Timed{cmd_, cmd_ns_, have_cmd_};
    const bool fresh = c.have && elapsed_ns(end, c.at) <= timeout_ns_;
    ValveCommand u = fresh ? c.cmd : ValveCommand{};
    apply_valve_faults(u);
    plant_.step(u);
    ++stats_.periods;
    if (!fresh) ++stats_.stale_periods;
  }
  if (periods == 0) {
    ValveCommand u{};
    apply_valve_faults(u);  // the plant's time for the sensor faults
  }
  in_force_ = Timed{cmd_, cmd_ns_, have_cmd_};
  log_n_ = 0;
  const Measurement y = plant_.measure();
  can::SensorFrame s{y.x1, y.p, counter_out_};
  apply_sensor_faults(s);
  TxFrame f;
  f.id = cfg_.ids.sensor;
  can::encode(s, f.data, cfg_.e2e_profile);
  const PlantFault* crc = nullptr;
  if (fault_on(PlantFaultKind::CrcError, crc) && spaced(crc_acc_, crc->value)) {
    f.data[0] ^= 0x01;  // one bit off: the CRC no longer matches
    ++stats_.sensor_corrupted;
  }
  if (forged_) {  // the second sender numbers its frame one ahead of the genuine one
    forged_frame_.id = cfg_.ids.sensor;
    can::encode(can::SensorFrame{onset_x1_[static_cast<int>(PlantFaultKind::ForgedSender)],
                                 onset_p_[static_cast<int>(PlantFaultKind::ForgedSender)],
                                 can::next_counter(s.counter)},
                forged_frame_.data, cfg_.e2e_profile);
    ++stats_.forged_sent;
  }
  if (!sent_) ++stats_.sensor_suppressed;
  prev_counter_ = s.counter;
  counter_out_ = can::next_counter(counter_out_);
  has_auth_ = false;
  if (mac_ != nullptr && sent_) {  // signed after the injected faults: the MAC holds, E2E judges
    auth_.id = cfg_.ids.sensor_auth;
    auth_.dlc = can::secoc::kAuthDlc;
    has_auth_ = secoc_tx_.sign(*mac_, can::kSensorDataId, f.data, f.dlc, auth_.data);
  }
  if (mac_ != nullptr && forged_) {
    // The second sender has no key: it numbers its freshness one ahead, as it does its counter,
    // and can only guess the MAC (here one that is always wrong: the genuine one inverted).
    forged_auth_ = auth_;
    const std::uint32_t fv = std::uint32_t(secoc_tx_.next());
    for (int i = 0; i < 4; ++i) forged_auth_.data[i] = static_cast<std::uint8_t>(fv >> (8 * i));
    for (std::size_t i = can::secoc::kFreshnessBytes; i < 8; ++i) forged_auth_.data[i] ^= 0xFFu;
  }
  return f;
}

// A fraction `rate` (NaN: 1) of the frames, evenly spaced (0.5: every other one, 0.1: every
// 10th): the worst case for a receiver that counts consecutive errors, and deterministic.
bool PlantNode::spaced(double& acc, double rate) noexcept {
  acc += std::isnan(rate) ? 1.0 : rate;
  if (acc < 1.0 - 1e-9) return false;
  acc -= 1.0;
  return true;
}

bool PlantNode::fault_on(PlantFaultKind k, const PlantFault*& f) const noexcept {
  for (const PlantFault& x : cfg_.faults)
    if (x.kind == k && x.active(time_)) return f = &x, true;
  return false;
}

bool PlantNode::forged_frame(TxFrame& f) const noexcept {
  if (forged_) f = forged_frame_;
  return forged_;
}

bool PlantNode::forged_auth(TxFrame& f) const noexcept {
  if (forged_ && mac_ != nullptr) f = forged_auth_;
  return forged_ && mac_ != nullptr;
}

void PlantNode::apply_valve_faults(ValveCommand& u) noexcept {
  time_ = plant_.time();
  if (cfg_.faults.empty()) return;
  const PlantFault* f = nullptr;
  if (fault_on(PlantFaultKind::SupplyStuckOpen, f)) u.supply = true;
  if (fault_on(PlantFaultKind::SupplyStuckClosed, f)) u.supply = false;
  if (fault_on(PlantFaultKind::ExhaustStuckOpen, f)) u.exhaust = true;
  if (fault_on(PlantFaultKind::ExhaustStuckClosed, f)) u.exhaust = false;
  plant_.set_supply_override(fault_on(PlantFaultKind::SupplyLoss, f)
                                 ? (std::isnan(f->value) ? cfg_.plant.model.P0 : f->value)
                                 : std::nan(""));
}

void PlantNode::apply_sensor_faults(can::SensorFrame& s) noexcept {
  const can::SensorFrame before = genuine_;  // the previous tick's genuine reading
  genuine_ = s;
  sent_ = true;
  forged_ = false;
  if (cfg_.faults.empty()) return;
  const ActuatorModel& m = cfg_.plant.model;
  bool corrupted = false;
  for (int i = 0; i < kPlantFaultKinds; ++i) {
    const PlantFaultKind k = static_cast<PlantFaultKind>(i);
    const PlantFault* f = nullptr;
    const bool on = fault_on(k, f);
    if (on && !was_on_[i]) onset_x1_[i] = before.x1_m, onset_p_[i] = before.p_pa;
    was_on_[i] = on;
    if (!on) continue;
    switch (k) {
      case PlantFaultKind::PositionFrozen: s.x1_m = onset_x1_[i]; break;
      case PlantFaultKind::PressureFrozen: s.p_pa = onset_p_[i]; break;
      case PlantFaultKind::PositionJump: s.x1_m = m.x1_max * fault_rng_.uniform(); break;
      case PlantFaultKind::PressureJump: s.p_pa = m.P0 + (m.PS - m.P0) * fault_rng_.uniform(); break;
      case PlantFaultKind::PositionOffset: s.x1_m += f->value; break;
      case PlantFaultKind::PressureOffset: s.p_pa += f->value; break;
      case PlantFaultKind::PositionNoise: s.x1_m += f->value * fault_rng_.normal(); break;
      case PlantFaultKind::PressureNoise: s.p_pa += f->value * fault_rng_.normal(); break;
      case PlantFaultKind::PositionDrift: s.x1_m += f->value * (time_ - f->start); break;
      case PlantFaultKind::PressureDrift: s.p_pa += f->value * (time_ - f->start); break;
      case PlantFaultKind::SensorSilent: sent_ = false; break;
      case PlantFaultKind::CounterError:
        if (prev_counter_ != can::kCounterInvalid && spaced(counter_acc_, f->value))
          s.counter = prev_counter_;  // repeated: the receiver refuses it
        else
          continue;
        break;
      case PlantFaultKind::ForgedSender: forged_ = true; continue;
      default: continue;  // valve, supply and CRC faults: elsewhere
    }
    corrupted = true;
  }
  if (corrupted) ++stats_.sensor_corrupted;
}

bool PlantNode::take_auth(TxFrame& out) noexcept {
  if (!has_auth_) return false;
  has_auth_ = false;
  out = auth_;
  return true;
}

}  // namespace clutchctl::node
