#include "controller/robust/valve_air.hpp"

#include <algorithm>
#include <cmath>

namespace clutchctl {

namespace {
constexpr std::int64_t kNever = -(std::int64_t(1) << 40);
}  // namespace

ValveAir::ValveAir(const ActuatorModel& m, const RobustParams& p, double period) noexcept
    : orifice_(p.valves.kappa), orifice_on_(p.valves.orifice), RT_(m.R * m.T0), PS_(m.PS), P0_(m.P0),
      T_(period) {
  const double rated = rated_umax(m);
  umax_[0] = p.valves.umax_supply > 0.0 ? p.valves.umax_supply : rated;
  umax_[1] = p.valves.umax_exhaust > 0.0 ? p.valves.umax_exhaust : umax_[0];
  const ValveBelief& v = p.valves;
  const double dead = p.predict_delays ? v.dead_time : 0.0;
  const double on = p.predict_delays ? 1.0 : 0.0;
  open_lag_[0] = dead + on * v.supply_open_delay;
  open_lag_[1] = dead + on * v.exhaust_open_delay;
  close_lag_[0] = dead + on * v.supply_close_delay;
  close_lag_[1] = dead + on * v.exhaust_close_delay;
  // Rest needs the true valves quiet: the longest configured lag whether or not IV predicts it.
  const double lag = v.dead_time + std::max(v.supply_close_delay, v.exhaust_close_delay);
  quiet_ticks_ = static_cast<std::int64_t>(std::ceil((lag + p.rest_quiet) / period - 1e-9));
  const double open = v.dead_time + std::max(v.supply_open_delay, v.exhaust_open_delay);
  event_ticks_ = static_cast<std::int64_t>(std::ceil(std::max(lag, open) / period - 1e-9));
  reset();
}

void ValveAir::reset() noexcept {
  k_ = 0;
  cmd_ = 0;
  last_open_[0] = last_open_[1] = last_close_[0] = last_close_[1] = kNever;
  gain_[0] = gain_[1] = 1.0;
}

double ValveAir::rate(int i, double p) const noexcept {
  // eq (IV.7): the rated flow, corrected, through the orifice law if IV believes in it.
  if (i == 0) {
    if (p >= PS_) return 0.0;
    return RT_ * umax_[0] * gain_[0] * (orifice_on_ ? orifice_.fraction(p / PS_) : 1.0);
  }
  if (p <= P0_) return 0.0;
  return RT_ * umax_[1] * gain_[1] * (orifice_on_ ? p / PS_ * orifice_.fraction(P0_ / p) : 1.0);
}

double ValveAir::open_time(int i, int n) const noexcept {
  return std::max(0.0, double(n) * T_ + close_lag_[i] - open_lag_[i]);
}

double ValveAir::in_flight(int i, double p) const noexcept {
  const double now = double(k_) * T_;
  const double t_open = double(last_open_[i]) * T_ + open_lag_[i];
  double t_close;
  if (cmd_ != 0 && valve_of(cmd_) == i) {
    t_close = now + close_lag_[i];
  } else {
    if (last_close_[i] < last_open_[i] || last_open_[i] == kNever) return 0.0;
    t_close = double(last_close_[i]) * T_ + close_lag_[i];
  }
  return std::max(0.0, t_close - std::max(now, t_open)) * rate(i, p);
}

bool ValveAir::busy() const noexcept {
  if (cmd_ != 0) return true;
  const std::int64_t last = std::max(last_close_[0], last_close_[1]);
  return k_ - last < quiet_ticks_;
}

bool ValveAir::event_within(int n) const noexcept {
  const std::int64_t last =
      std::max(std::max(last_open_[0], last_open_[1]), std::max(last_close_[0], last_close_[1]));
  return k_ - last <= n + event_ticks_;
}

void ValveAir::commit(int w) noexcept {
  if (w != cmd_) {
    if (cmd_ != 0) last_close_[valve_of(cmd_)] = k_;
    if (w != 0) last_open_[valve_of(w)] = k_;
    cmd_ = w;
  }
  ++k_;
}

void ValveAir::learn_gain(int i, double r, double step, double lo, double hi) noexcept {
  double& g = gain_[i];
  g = std::clamp(g * (1.0 + step * (r - 1.0)), lo, hi);
}

}  // namespace clutchctl
