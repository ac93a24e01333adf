// IV's model of its two valves in air (x3 = p V, times R T0): the rate an open valve moves air
// at the chamber pressure (docs/EQUATIONS.md, eq (IV.7)), the physical open time of a command
// of n periods, the air still in flight after a close command, whether the valves have been
// quiet long enough for a rest, and the rated-flow corrections the fine pulses teach.
// Real-time safe: fixed-size state, no allocation.
#pragma once

#include <cstdint>

#include "controller/robust/params.hpp"
#include "controller/robust/pulse_planner.hpp"
#include "model/actuator.hpp"
#include "model/valve_model.hpp"

namespace clutchctl {

// Supply 0, exhaust 1 for a command +1 / -1.
inline int valve_of(int w) noexcept { return w > 0 ? 0 : 1; }

class ValveAir {
 public:
  ValveAir() = default;
  ValveAir(const ActuatorModel& m, const RobustParams& p, double period) noexcept;
  void reset() noexcept;

  // x3 rate of valve i (0 supply, 1 exhaust) open at chamber pressure p [J/s].
  double rate(int i, double p) const noexcept;
  // Physical open time of a command of n periods to valve i [s].
  double open_time(int i, int n) const noexcept;
  // Air valve i still passes if its command ended now [J].
  double in_flight(int i, double p) const noexcept;
  // A valve is open or closed less than the quiet time ago: no rest yet.
  bool busy() const noexcept;
  // A valve event (open or close command) within the last n + its lag periods.
  bool event_within(int n) const noexcept;
  // The command that went to the valves this period (+1, 0, -1); advances the period.
  void commit(int w) noexcept;

  // Valve i at chamber pressure p as the pulse planner sees it.
  PulseValve pulse(int i, double p) const noexcept { return PulseValve{T_, open_lag_[i], close_lag_[i], rate(i, p)}; }
  double period() const noexcept { return T_; }
  int command() const noexcept { return cmd_; }  // at the valves now
  double gain(int i) const noexcept { return gain_[i]; }
  // A pulse of valve i moved r times the air it was to: the rated flow follows by `rate` of
  // the error, within [lo, hi].
  void learn_gain(int i, double r, double step, double lo, double hi) noexcept;

 private:
  OrificeFlow orifice_;
  bool orifice_on_ = false;
  double RT_ = 0.0, PS_ = 0.0, P0_ = 0.0;
  double T_ = 1e-3, umax_[2] = {0.0, 0.0};
  double open_lag_[2] = {0.0, 0.0}, close_lag_[2] = {0.0, 0.0};  // command to action [s]
  std::int64_t quiet_ticks_ = 0, event_ticks_ = 0;
  // State.
  std::int64_t k_ = 0;
  int cmd_ = 0;  // command at the valves now
  std::int64_t last_open_[2] = {0, 0}, last_close_[2] = {0, 0};
  double gain_[2] = {1.0, 1.0};
};

}  // namespace clutchctl
