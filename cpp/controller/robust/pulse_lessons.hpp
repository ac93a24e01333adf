// What a fine pulse's two rests tell besides the valves' rated flow (valve_air.hpp): whether the
// piston sticks (its air went in but hardly moved it), and the air per position the pulse
// really moved, which sizes the next pulses to the same target once the estimate's slope made
// one miss (no alternating between two rests about the target; the S of docs/EQUATIONS.md,
// eq (IV.8)). Real-time safe, pure state.
#pragma once

#include <algorithm>
#include <cmath>

#include "controller/robust/load_estimator.hpp"
#include "controller/robust/params.hpp"
#include "model/actuator.hpp"

namespace clutchctl {

class PulseLessons {
 public:
  PulseLessons() = default;
  PulseLessons(const ActuatorModel& m, const RobustParams& p, double near_zero) noexcept
      : friction_(p.friction), band_x_(p.rest_band_x), reach_(p.sec_reach), floor_(0.3 * m.A * m.P0),
        lo_(2.0 * near_zero), hi_(m.x1_max - 2.0 * near_zero) {}
  void reset() noexcept {
    sec_ = sec_x_ = 0.0;
    stuck_ = sec_on_ = false;
  }

  // The piston was seen to stick (for good).
  bool stuck() const noexcept { return stuck_; }
  // A new target: its pulses are sized on the estimate again until one misses.
  void new_target() noexcept { sec_on_ = false; }

  // A fine pulse in direction d that was to move `pred` [J] took the piston from the rest at x0
  // to the one at xa and moved dx3 [J] of air; x1_ref its target, pair_first: it was the first
  // of a pair (which goes past the target on purpose).
  void learn(double x0, double xa, double dx3, double pred, int d, const LoadEstimator& est, double x1_ref,
             bool pair_first) noexcept {
    const double dx = xa - x0;
    // Its air went in but moved the piston by less than a quarter of what that air moves it on
    // the estimate's slope, off both stops: the piston sticks.
    const bool off_stops = xa > lo_ && xa < hi_;
    if (off_stops && std::fabs(dx3) > 0.5 * pred && std::fabs(dx) < 0.25 * std::fabs(dx3) / est.slope(xa, d))
      stuck_ = true;
    // The measured slope only from a pulse that moved the piston clearly, with the air, on a
    // piston that does not stick: with friction the air between two rests is also the change
    // of the friction's share (a stuck pulse's air comes out in the next one).
    if (stuck_ || (friction_ && est.friction() > LoadEstimator::kFrictionSure)) {
      sec_ = 0.0;
    } else if (std::fabs(dx) > 2.0 * band_x_ && dx * dx3 > 0.0) {
      sec_ = dx3 / dx;
      sec_x_ = 0.5 * (xa + x0);
      // The estimate's slope sized a pulse that made the error worse: from here on to this
      // target the measured one sizes them (else the two rests about the target alternate).
      if (!pair_first && std::fabs(x1_ref - xa) > std::fabs(x1_ref - x0)) sec_on_ = true;
    }
  }

  // The slope [J/m] that sizes a pulse from xa: near the last pulse, once it is on, its measured
  // one (two rests of the same plant a fraction of a millimetre apart say more about the slope
  // there than the estimate S does), within 3x of S; else S.
  double slope(double xa, double S) const noexcept {
    if (sec_on_ && sec_ > 0.0 && std::fabs(xa - sec_x_) < reach_) return std::clamp(sec_, floor_, 3.0 * S);
    return S;
  }

 private:
  bool friction_ = true;
  double band_x_ = 0.0, reach_ = 0.0, floor_ = 0.0, lo_ = 0.0, hi_ = 0.0;
  // The last fine pulse's measured air per position, rest to rest [J/m] (0: none) and where
  // (midpoint of its two rests); used only on a piston not seen to stick, as a stuck pulse's
  // air comes out in the next one's move.
  double sec_ = 0.0, sec_x_ = 0.0;
  bool stuck_ = false;
  bool sec_on_ = false;  // a pulse to this target made the error worse: size by sec_
};

}  // namespace clutchctl
