#include "controller/robust.hpp"

#include <algorithm>
#include <cmath>

namespace clutchctl {

namespace {
inline int sgn_int(double v) noexcept { return (v > 0.0) - (v < 0.0); }
// Rest to rest, a piston that moved less than this [m] did not move (position noise).
constexpr double kMoved = 20e-6;
}  // namespace

RobustCore::RobustCore(const ActuatorModel& m, const RobustParams& p, double period,
                       double near_zero) noexcept
    : m_(m), p_(p), near_zero_(near_zero), rest_(p), velocity_(p.dyn_half), air_(m, p, period), est_(m, p),
      planner_(p), lessons_(m, p, near_zero), landing_(p),
      hold_grace_ticks_(int(std::lround(p.hold_grace / period))) {
  reset();
}

void RobustCore::reset() noexcept {
  mode_ = RobustMode::Settle;
  air_.reset();
  have_ref_ = false;
  ref_prev_ = 0.0;
  dir_ = 1;
  move_dir_ = pulse_dir_ = pulse_left_ = pulse_valve_ = fine_count_ = 0;
  dyn_wait_ = 0;
  pair_pending_ = false;
  pulse_pred_ = 0.0;
  have_rest_ = false;  // and with it quiet_since_rest_, read only once there is a rest
  rest_x3_ = rest_x_ = 0.0;
  hold_x_ = 0.0;
  hold_ticks_ = 0;
  lessons_.reset();
  landing_.reset();
  window_.reset();
  est_.reset();
}

void RobustCore::learn_moving() noexcept {
  const int h = velocity_.half(), n = velocity_.span();
  if (window_.size() < n) return;
  if (dyn_wait_ > 0) {
    --dyn_wait_;
    return;
  }
  const double T = air_.period();
  // At rest (most ticks): the window's ends tell it without the fit.
  const double span = window_.x1(0) - window_.x1(n - 1);
  if (std::fabs(span) < p_.dyn_v_min * double(h) * T) return;
  // A valve event inside the window bends the pressure and the acceleration: no sample.
  if (air_.event_within(n)) return;
  const SavitzkyGolay<K>::Fit f = velocity_.fit(window_, T);
  // Off both stops (they carry the load) and sliding: past the Stribeck range only Fc is left.
  if (std::fabs(f.v) < p_.dyn_v_min || f.x1_min <= 2.0 * near_zero_ || f.x1_max >= m_.x1_max - 2.0 * near_zero_)
    return;
  est_.path_sample(f.x1, f.p, f.v, f.a);
  dyn_wait_ = p_.dyn_every - 1;
}

double RobustCore::tol(double x1_ref) const noexcept {
  return (x1_ref >= p_.fine_min && x1_ref <= p_.fine_max) ? p_.fine_tol : p_.coarse_tol;
}

void RobustCore::plan(double xa, double pa, double e) noexcept {
  const int d = e > 0.0 ? 1 : -1;
  const int i = valve_of(d), j = 1 - i;
  // The estimate's slope, or near the last fine pulse its measured one.
  const double S = lessons_.slope(xa, est_.slope(xa, d));
  // Air to the target, eq (IV.8). On a reversal with friction, from the air measured at this
  // rest to the target's air approached in direction d: the piston also has to cross its stick
  // band (2 Fc), which the slope alone does not see.
  double need = S * std::fabs(e);
  // Only for a friction the estimate is sure of (above twice its own std and 20 N).
  const bool sticky =
      p_.friction &&
      est_.friction() > std::max(LoadEstimator::kFrictionSure, 2.0 * std::sqrt(std::max(0.0, est_.friction_var()))) &&
      (lessons_.stuck() || !p_.stick_seen);
  if (sticky && d != dir_) {
    const double across = double(d) * (est_.x3_target(ref_prev_, d) - pa * m_.V(xa));
    if (across > 0.0) need = std::max(need, across);
  }
  PulseAsk q;
  q.need = need;
  q.tol_air = 0.5 * tol(ref_prev_) * S;
  q.reach = S * p_.pair_reach;
  q.error = std::fabs(e);
  q.tol = tol(ref_prev_);
  q.fine_count = fine_count_;
  q.pair_pending = pair_pending_;
  const PulseValve fwd = air_.pulse(i, pa);
  const PulsePlan chosen = planner_.decide(q, fwd, air_.pulse(j, pa));
  pair_pending_ = chosen.pair;
  if (chosen.first == 0) {
    mode_ = RobustMode::Hold;
    return;
  }
  pulse_valve_ = i;
  pulse_dir_ = d;
  pulse_left_ = chosen.first;
  pulse_pred_ = fwd.air(chosen.first);
  mode_ = RobustMode::Pulse;
}

void RobustCore::on_rest(double xa, double pa) noexcept {
  const double x3a = pa * m_.V(xa);
  // Since the last rest: how far the piston went (rest_x_ is the previous rest once there is one).
  const double dx = xa - rest_x_;
  const bool after_pulse = pulse_pred_ > 0.0 && have_rest_;
  const bool moved = have_rest_ && std::fabs(dx) > kMoved;
  if (after_pulse) {
    // What a fine pulse's two rests tell: the air it moved and how far.
    const double dx3 = x3a - rest_x3_;
    if (p_.adapt_valves && pulse_pred_ > 0.5) {
      const double r = std::fabs(dx3) / pulse_pred_;
      if (r > 0.5 && r < 2.0) air_.learn_gain(pulse_valve_, r, p_.valve_gain_rate, p_.valve_gain_min, p_.valve_gain_max);
    }
    lessons_.learn(rest_x_, xa, dx3, pulse_pred_, pulse_dir_, est_, ref_prev_, pair_pending_);
  }
  landing_.rest(xa, ref_prev_, lessons_.stuck());
  pulse_pred_ = 0.0;
  if (moved) dir_ = dx > 0.0 ? 1 : -1;
  // Off the rest stop only: there the stop carries the load. A rest after a pulse that did not
  // move the piston lies inside the stick band: the weaker measurement.
  const bool stuck = after_pulse && !moved;
  // No valve since the last rest and the piston where the last rest taken was: the same balance
  // measured again (a new target from Hold re-settles on the rest it already learnt from, once
  // per target, or per period while a ramp moves the target). It adds no information: not
  // learnt twice. Against the rest taken, not the last one seen: a creep in steps under kMoved
  // is learnt once it has gone kMoved.
  const bool repeat = have_rest_ && quiet_since_rest_ && std::fabs(xa - taken_x_) <= kMoved;
  if (!repeat) {
    taken_x_ = xa;
    if (p_.adapt_load && xa > 2.0 * near_zero_) est_.rest(xa, pa, dir_, stuck ? p_.stuck_noise : p_.force_noise);
  }
  quiet_since_rest_ = true;
  rest_x3_ = x3a;
  rest_x_ = xa;
  have_rest_ = true;
  // The rest corrected the estimate here; the next motion measures its own error.
  est_.path_end();
}

int RobustCore::want(double x1, double p, double x1_ref) noexcept {
  window_.push(x1, p);
  const double x3 = p * m_.V(x1);
  if (p_.adapt_load && p_.learn_moving) learn_moving();

  if (!have_ref_ || x1_ref != ref_prev_) {
    have_ref_ = true;
    ref_prev_ = x1_ref;
    pulse_pred_ = 0.0;  // a pulse interrupted by a new target teaches nothing
    fine_count_ = 0;
    pair_pending_ = false;
    lessons_.new_target();
    landing_.new_target(x1_ref, x1);
    if (x1_ref < near_zero_) {
      mode_ = RobustMode::Release;
    } else {
      const int d = x1_ref > x1 ? 1 : -1;
      const double pend = x3 + air_.in_flight(0, p) - air_.in_flight(1, p);
      const double need = est_.x3_target(x1_ref, d) - pend;
      const int i = need > 0.0 ? 0 : 1;
      if (mode_ == RobustMode::Move || std::fabs(need) > 1.5 * air_.open_time(i, 1) * air_.rate(i, p)) {
        move_dir_ = sgn_int(need);
        mode_ = move_dir_ != 0 ? RobustMode::Move : RobustMode::Settle;
      } else if (mode_ == RobustMode::Hold) {
        mode_ = RobustMode::Settle;
      }
    }
  }

  int w = 0;
  switch (mode_) {
    case RobustMode::Release:
      // To the rest stop: exhaust until there; the stop holds it.
      if (x1 >= near_zero_) w = -1;
      else mode_ = RobustMode::Settle;
      dir_ = -1;
      break;
    case RobustMode::Move: {
      const int d = move_dir_, i = valve_of(d);
      // On a piston that sticks, aim short by the overshoot the last moves this way froze in.
      const double aim = landing_.aim(d, lessons_.stuck());
      const double tgt = est_.x3_target(x1_ref - double(d) * aim, x1_ref > x1 ? 1 : -1);
      const double now_c = x3 + double(d) * air_.in_flight(i, p);  // air at rest if closed now
      if (double(d) * (x1 - x1_ref) >= 0.0) {
        // Past the target already: the load is lighter than the estimate says, and more air
        // would only carry the piston further.
        mode_ = RobustMode::Settle;
      } else if (air_.command() == d) {
        const double next_c = now_c + double(d) * air_.rate(i, p) * air_.period();
        // Close now or one period later, whichever lands nearer the target's air.
        if (double(d) * (now_c - tgt) >= 0.0 || std::fabs(now_c - tgt) <= std::fabs(next_c - tgt))
          mode_ = RobustMode::Settle;
        else
          w = d;
      } else if (double(d) * (now_c - tgt) >= 0.0) {
        mode_ = RobustMode::Settle;
      } else {
        w = d;
      }
      dir_ = d;
      if (mode_ == RobustMode::Settle) landing_.move_ended(d);
      break;
    }
    case RobustMode::Pulse:
      w = pulse_dir_;
      break;
    case RobustMode::Settle:
    case RobustMode::Hold: {
      if (mode_ == RobustMode::Hold && hold_ticks_ < hold_grace_ticks_) ++hold_ticks_;
      // The rest test, eq (IV.9): the valves quiet and the window still.
      double xa = 0.0, pa = 0.0;
      if (window_.size() < rest_.window() || air_.busy() || !rest_.still(window_, xa, pa)) break;
      const bool settling = mode_ == RobustMode::Settle;
      if (settling) {
        on_rest(xa, pa);
        hold_x_ = xa;
        hold_ticks_ = 0;
      }
      const double e = x1_ref - xa;
      // Hold wakes up only at twice the tolerance: no hunting about its edge; with hold_wake,
      // only once the piston really moved (not on noise, nor a new plan of the same rest).
      const double band = (settling ? 1.0 : 2.0) * tol(x1_ref);
      const bool wake = settling || p_.hold_wake <= 0.0 || hold_ticks_ < hold_grace_ticks_ ||
                        std::fabs(xa - hold_x_) > p_.hold_wake;
      mode_ = RobustMode::Hold;
      if (p_.fine && x1_ref >= near_zero_ && std::fabs(e) > band && wake) {
        hold_x_ = xa;  // a plan that holds again waits for the next real motion
        plan(xa, pa, e);  // from Hold: the same rest as before, nothing new to learn
        if (mode_ == RobustMode::Pulse) {
          ++fine_count_;
          rest_x3_ = pa * m_.V(xa);
          rest_x_ = xa;
          dir_ = pulse_dir_;
          w = pulse_dir_;
        }
      }
      break;
    }
  }
  return w;
}

void RobustCore::commit(int w) noexcept {
  if (mode_ == RobustMode::Pulse && w == pulse_dir_ && w != 0) {
    if (--pulse_left_ <= 0) mode_ = RobustMode::Settle;  // closes next period
  }
  if (w != 0) quiet_since_rest_ = false;
  air_.commit(w);
}

void RobustCore::refuse() noexcept {
  if (mode_ == RobustMode::Move || mode_ == RobustMode::Pulse) mode_ = RobustMode::Settle;
  pulse_pred_ = 0.0;
  window_.restart();
  have_ref_ = false;  // re-plan from the next trusted sample
  quiet_since_rest_ = false;  // what the valves did meanwhile is not known (the node may vent)
  commit(0);
}

}  // namespace clutchctl
