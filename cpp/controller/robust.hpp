// Controller IV: the dual-mode idea made robust for a real, worn clutch (docs/CONTROL.md).
//
// Model (1) is isothermal, so x3 = p V is the air in the chamber (times R T0), and at rest the
// position is fixed by the air alone: x3*(x1) of eq (2). IV therefore controls air, not a
// switching surface:
//  * move: open the valve towards the target's air x3*(x1_ref) and close it when the air already
//    committed (the valve stays open for the dead time and the closing delay after the close
//    command, predicted with the valve model) reaches it: the last pulse lands on the target;
//    on a piston seen to stick, short of it by the overshoot friction froze in the last moves;
//  * settle: wait, valves closed, until the piston is at rest (position and pressure still over
//    a window and not at the turning point of a swing, no valve event pending);
//  * fine: from rest, one pulse of the length whose predicted air moves the piston onto the
//    target (or, below the smallest pulse, the first pulse of a supply/exhaust pair whose net
//    air does, going at most pair_reach past the target; the nearest pair if none fits the
//    tolerance but it more than halves the error), then settle again and repeat while
//    the error exceeds the tolerance; once a pulse to this target made the error worse, the
//    last pulse's measured air per position sizes the next (no hunting between two rests);
//  * adapt: every rest point is a measurement of the static balance A (p - P0) = fl(x1) +- Fc
//    (eq 22 with Coulomb friction against the last motion); recursive least squares with
//    forgetting estimates Kl, Ml, Ll and Fc, projected onto plausible ranges, once per rest
//    (no new data, no update: no drift while parked). The air each fine pulse really moved
//    (x3 rest to rest) scales the valve model's rated flow;
//  * learn while moving: the first move of a sequence comes before any rest, so a wrong preset
//    would put it 1-3 mm off. While the piston slides, the dynamic balance
//    A (p - P0) - M x1'' - D x1' = fl(x1) + Fc sgn(x1') (x1' and x1'' from a centred
//    Savitzky-Golay fit of the last samples) measures the estimate's error along the path (a
//    small RLS of a Kl and an Ll correction); the air targets add it until the next rest, so
//    the move's close decision already uses the load it is passing through.
// Each part can be switched off for an ablation (RobustParams' fields flagged kAblation). The jobs are parts of their own under
// controller/robust/ (the sample window, the rest test, the velocity fit, the valves' air, the
// load estimate, the pulse decision, the pulses' lessons, the landing aim); this class is the
// mode machine over them. Its
// mathematics: docs/EQUATIONS.md, eqs (IV.1)-(IV.10). Real-time safe: fixed-size state, no
// allocation, no throw.
#pragma once

#include <cstdint>

#include "controller/robust/landing_aim.hpp"
#include "controller/robust/load_estimator.hpp"
#include "controller/robust/params.hpp"
#include "controller/robust/pulse_lessons.hpp"
#include "controller/robust/pulse_planner.hpp"
#include "controller/robust/rest_detector.hpp"
#include "controller/robust/sample_window.hpp"
#include "controller/robust/savitzky_golay.hpp"
#include "controller/robust/valve_air.hpp"
#include "model/actuator.hpp"

namespace clutchctl {

class RobustCore {
 public:
  RobustCore() = default;
  RobustCore(const ActuatorModel& m, const RobustParams& p, double period, double near_zero) noexcept;
  void reset() noexcept;

  // The valve command IV wants this period (+1 supply, 0, -1 exhaust) from trusted measurements.
  int want(double x1, double p, double x1_ref) noexcept;
  // The command that really went to the valves this period (after the timing limits).
  void commit(int w) noexcept;
  // A period whose measurements or reference were refused: valves closed, motion abandoned,
  // the rest window restarts.
  void refuse() noexcept;

  RobustMode mode() const noexcept { return mode_; }
  LoadEstimate load(double x1_ref) const noexcept { return est_.load(x1_ref); }
  // Start from a saved estimate (clutchd's state file): Kl, Ml, Ll, Fc clamped into load_range
  // (a non-finite one keeps its value), updates as given (p_std is derived, not read). The
  // covariance stays as it is (the prior after reset()): a clutch that changed while the
  // estimate was stored is relearned as fast as a new one.
  void set_load(const LoadEstimate& L) noexcept { est_.set_load(L); }
  double valve_gain(int i) const noexcept { return air_.gain(i); }
  // Air IV aims at for x1_ref approached in direction d, x3*(x1_ref) of the estimate [J].
  double x3_target(double x1_ref, int d) const noexcept { return est_.x3_target(x1_ref, d); }

 private:
  static constexpr int K = RobustParams::kMaxWindow;
  void on_rest(double xa, double pa) noexcept;
  void plan(double xa, double pa, double e) noexcept;
  void learn_moving() noexcept;     // a dynamic balance sample from the window, if sliding
  double tol(double x1_ref) const noexcept;

  ActuatorModel m_;
  RobustParams p_;
  double near_zero_ = 0.2e-3;
  // The parts.
  SampleWindow<K> window_;
  RestDetector rest_;
  SavitzkyGolay<K> velocity_;
  ValveAir air_;
  LoadEstimator est_;
  PulsePlanner planner_;
  PulseLessons lessons_;
  LandingAim landing_;
  int hold_grace_ticks_ = 0;  // hold_grace in periods

  // The mode machine's state.
  RobustMode mode_ = RobustMode::Settle;
  double ref_prev_ = 0.0;
  bool have_ref_ = false;
  int dir_ = 1;                       // direction of the last motion (friction)
  int move_dir_ = 0;
  int pulse_dir_ = 0, pulse_left_ = 0, pulse_valve_ = 0, fine_count_ = 0;
  int dyn_wait_ = 0;
  bool pair_pending_ = false;  // the last pulse was the first of a pair
  double pulse_pred_ = 0.0;           // air the last fine pulse was to move [J]; 0: none
  double rest_x3_ = 0.0, rest_x_ = 0.0;
  double hold_x_ = 0.0;               // the rest Hold was decided at [m] (hold_wake)
  int hold_ticks_ = 0;                // periods since then (hold_grace)
  bool have_rest_ = false;
  bool quiet_since_rest_ = false;    // no valve commanded since the last rest (with have_rest_)
  double taken_x_ = 0.0;              // the last rest not taken for a repeat [m] (with have_rest_)
};

}  // namespace clutchctl
