// IV's fine pulse decision from rest (docs/EQUATIONS.md, eq (IV.8)): given the air to the target
// and what one period more of each valve adds, the single pulse that lands nearest, accepted
// within twice the air tolerance; else, well outside the tolerance, the first pulse of a
// supply/exhaust pair whose net air fits (going at most `reach` past the target), or the
// nearest pair if it more than halves the error; else a single pulse that clearly improves on
// holding still. Pure: the mode machine (robust.hpp) gathers the inputs and carries the pulse
// out. Real-time safe.
#pragma once

#include <algorithm>
#include <cmath>

#include "controller/robust/params.hpp"

namespace clutchctl {

// One valve as the planner sees it: a command of n periods moves air(n) [J].
struct PulseValve {
  double period = 1e-3;                    // [s]
  double open_lag = 0.0, close_lag = 0.0;  // command to action [s]
  double rate = 0.0;                       // x3 rate while open [J/s]; 0: this valve cannot act
  // Physical open time of n periods, times the rate (ValveAir::open_time, ValveAir::rate).
  double air(int n) const noexcept { return std::max(0.0, double(n) * period + close_lag - open_lag) * rate; }
};

struct PulseAsk {
  double need = 0.0;      // air to the target in the pulse's direction [J], > 0
  double tol_air = 0.0;   // tolJ: half the position tolerance in air [J]
  double reach = 0.0;     // the pair's first pulse goes at most this much air past [J]
  double error = 0.0;     // |x1_ref - x1| [m]
  double tol = 0.0;       // the position tolerance [m]
  int fine_count = 0;     // fine pulses to this target so far
  bool pair_pending = false;  // the last pulse was the first of a pair: no pair again
};

struct PulsePlan {
  int first = 0;      // periods of the pulse to open now; 0: hold
  bool pair = false;  // it is the first of a pair (the pulse back is re-planned from its rest)
  int best = 0;       // the nearest single pulse [periods] (0: none improves on nothing)
  double best_res = 0.0;  // its residual air [J]
};

class PulsePlanner {
 public:
  PulsePlanner() = default;
  explicit PulsePlanner(const RobustParams& p) noexcept
      : max_pulse_(p.max_pulse), max_fine_(p.max_fine_pulses), pair_gain_(p.pair_gain) {}

  // fwd: the valve towards the target, back: the other one.
  PulsePlan decide(const PulseAsk& q, const PulseValve& fwd, const PulseValve& back) const noexcept {
    PulsePlan out;
    const double need = q.need, tolJ = q.tol_air;
    // Best single pulse.
    int best = 0;
    double best_res = need;
    for (int n = 1; n <= max_pulse_; ++n) {
      const double air = fwd.air(n), r = std::fabs(air - need);
      if (r < best_res) { best_res = r; best = n; }
      if (air > need) break;
    }
    out.best = best;
    out.best_res = best_res;
    int first = 0;
    bool pair = false;
    if (best > 0 && best_res <= 2.0 * tolJ) {
      first = best;  // one pulse lands inside the tolerance
    } else if (!q.pair_pending && back.rate > 0.0 && q.fine_count < max_fine_ && q.error > 2.0 * q.tol) {
      // Below the smallest pulse and well outside the tolerance: a pulse past the target and
      // one back whose net air fits, the shortest first pulse that allows it. The pulse back is
      // re-planned from the rest the first one reaches, and may not start another pair (no
      // ping-pong between two rests that each look like the first half of a pair).
      int near_n1 = 0;
      double near_r = need;
      for (int n1 = 1; n1 <= std::min(12, max_pulse_) && !pair; ++n1) {
        const double over = fwd.air(n1) - need;
        if (over <= 0.0) continue;
        if (over > q.reach) break;  // no long excursion past the target
        for (int n2 = 1; n2 <= max_pulse_; ++n2) {
          const double air = back.air(n2), r = std::fabs(air - over);
          if (r <= tolJ) { first = n1; pair = true; break; }
          if (r < near_r) { near_r = r; near_n1 = n1; }
          if (air > over) break;
        }
      }
      // No pair fits the tolerance where the pulses are coarse: the nearest, if it more than
      // halves the error (a single pulse could not).
      if (!pair && near_n1 > 0 && near_r < pair_gain_ * need && near_r < best_res &&
          q.fine_count + 2 <= max_fine_) {
        first = near_n1;
        pair = true;
      }
    }
    if (first == 0) {
      // A single pulse must really improve on holding still: by a fifth while fine pulses are
      // left, by half once they are used up (no hunting between two rests).
      const double keep = q.fine_count < max_fine_ ? 0.8 : 0.5;
      if (best > 0 && best_res < keep * need) first = best;
    }
    out.first = first;
    out.pair = pair;
    return out;
  }

 private:
  int max_pulse_ = 40, max_fine_ = 6;
  double pair_gain_ = 0.5;
};

}  // namespace clutchctl
