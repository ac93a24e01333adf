// Two monitors of what the piston does over seconds (docs/SAFETY.md, "Tracking and slow drift"),
// beside the per-frame and per-window rationality monitors (node/rationality.hpp):
//  - tracking: the measured position off its target by more than error_band while the valves
//    are commanded towards the target, for longer than the surest valve flow needs to stroke
//    the whole way (time_margin times that): the air does not do what it was asked; or
//    moving away from the target (creep), or sliding away while the readings' force balance
//    moves against that motion (force creep: a pressure reading that ramps);
//  - slow drift: with both valves closed (over the whole closing pipeline) model (1) says the
//    air x3 = p V(x1) cannot change (x3' = R T0 w = 0). A two-sided CUSUM of the change of the
//    measured p V(x1) per sample, less the allowed rate (leak_rate) per sample, accumulates a
//    reading that drifts far below the per-sample and per-window bounds; it trips at two
//    readings' bands (the air balance's tolerance), so it is silent on noise and quantisation.
// Both set ModelInconsistent (the status frame has no free bit; clutchd's stats count each) and
// latch like the rationality monitors; safety.rationality.enabled = false switches them off too
// (every monitor that judges the readings against physics).
// Fixed-size state, no allocation, no throw, deterministic.
#pragma once

#include <cstdint>
#include <string>

#include "controller/controller.hpp"
#include "model/fields.hpp"
#include "node/node_common.hpp"
#include "node/rationality.hpp"

namespace clutchctl::node {

// The creep window's longest span [ticks of 1 ms] (TrackingMonitor's fixed ring).
inline constexpr int kCreepWindowMax = 2000;
// Ticks over which the force creep takes a velocity from the positions.
inline constexpr int kVel = 4;

// config: safety.tracking.<field>
struct TrackingParams {
  bool enabled = true;
  // [m] off the target by more than this counts. 1 mm: 2.5 dead bands (0.4 mm) of III, above
  // every controller's settling error over the evaluation (docs/SAFETY.md), half the 2 mm the
  // issue allows the real position before the safe state.
  double error_band = 1e-3;
  // Of the full stroke's time at the surest flow (TrackingMonitor::limit_ticks): commanded ticks
  // towards the target beyond it trip.
  double time_margin = 2.0;
  // The real load may differ from the model's by this fraction (the evaluation's clutches: Kl,
  // Ml, Ll each x0.8 to x1.2, plus a margin): the limit's flows are taken at the pressures of
  // the strongest load (supply) and of the weakest less friction (exhaust).
  double load_tolerance = 0.3;
  // Creep: off the target by more than error_band while the piston's mean position moves away
  // from the target by more than creep_rate in each of four steps between five consecutive
  // quarters of creep_window, the same target and side all along, on every tick of
  // creep_confirm: it trips at once, whatever the valves do (TrackingMonitor::tick). A piston
  // that keeps moving away from its target is no stroke that needs its time: issue 22's
  // pressure ramp on the truck (the valves alternate, the piston sinks at 1.7 mm/s) tripped only
  // by the stroke limit above, 5.19 mm off. 0.5 mm/s: 0.25 mm/s, and parts of an eighth at
  // 4x the rate, tripped controller I's limit cycle on the truck (valveset II) 1.1-1.2 mm below
  // its target in the hour run (docs/SAFETY.md, "Tracking and slow drift").
  double creep_rate = 0.5e-3;
  double creep_window = 0.4;   // [s]
  double creep_confirm = 0.02;  // [s] (the force creep's too)
  // Force creep: off the target by more than error_band while the piston's mean position moves
  // away from it by more than force_rate in each of four steps between five consecutive parts of
  // force_window, and the force balance of model (1) over the parts' means changes *against*
  // that motion from the first part to the last by more than force_band (+ load_tolerance x the
  // model load's own change), on every tick of creep_confirm. A piston that slides one way has
  // one friction direction, so the balance cannot move against its motion by more than the
  // sliding friction changes; a pressure reading that ramps moves it (docs/SAFETY.md). A limit
  // cycle, whose readings are true, does not; a fast ramp trips it within 2 mm where the creep
  // rule alone did not.
  double force_window = 0.125;  // [s] 5 parts of 25 ms
  double force_rate = 2e-3;     // [m/s] a slide, not a settling piston's stick-slip
  double force_band = 100.0;    // [N] 2 x the truck's Fs - Fc

  template <class F> static void for_each_field(F&& fn) {
    using namespace field;
    using S = TrackingParams;
    fn(plain("enabled", "tracking monitor on"), &S::enabled);
    fn(range("error_band", "m", 0.0, 0.025, "position error off the target that counts", FieldInfo::kMinOpen),
       &S::error_band);
    fn(range("time_margin", "", 1.0, 100.0,
             "factor on the full stroke's time at the surest valve flow: ticks commanded towards the target "
             "while off it beyond that trip"),
       &S::time_margin);
    fn(range("load_tolerance", "", 0.0, 0.9,
             "fraction by which the real load may differ from the model's (the limit's flows at those pressures)"),
       &S::load_tolerance);
    fn(range("creep_rate", "m/s", 0.0, 0.1,
             "off the target and moving away from it faster than this over creep_window trips",
             FieldInfo::kMinOpen),
       &S::creep_rate);
    fn(range("creep_window", "s", 0.004, kCreepWindowMax * 1e-3,
             "the creep's part is a quarter of this: five parts, each of the four steps between them must show it"),
       &S::creep_window);
    fn(range("creep_confirm", "s", 0.0, 10.0, "how long a creep or a force creep must be seen before it trips"),
       &S::creep_confirm);
    fn(range("force_window", "s", 0.0, kCreepWindowMax * 1e-3,
             "the time over which the force creep is measured (five parts; 0: that rule off)"),
       &S::force_window);
    fn(range("force_rate", "m/s", 0.0, 0.1,
             "the force creep asks the piston to move away from its target faster than this in every part"),
       &S::force_rate);
    fn(range("force_band", "N", 0.0, 1e5,
             "change of the readings' force balance against a creeping piston's motion that trips"),
       &S::force_band);
  }
  std::string validate() const { return validate_fields(*this); }
};

// config: safety.drift.<field>
struct DriftParams {
  bool enabled = true;
  // [J/s] the change of p V(x1) with both valves closed that the actuator may show by itself
  // (leaks, the air's temperature settling after a stroke). Model (1) and the simulated plants:
  // none. A real actuator: set it from a bench measurement of its closed-valve pressure decay.
  double leak_rate = 0.0;
  // CUSUM threshold in readings' bands (V p_band + p A x1_band, rationality's bands): 2 = the
  // difference of two readings can reach it by noise and quantisation alone, no more.
  double threshold_bands = 2.0;

  template <class F> static void for_each_field(F&& fn) {
    using namespace field;
    using S = DriftParams;
    fn(plain("enabled", "slow-drift monitor on"), &S::enabled);
    fn(range("leak_rate", "J/s", 0.0, 1e4, "change of p V(x1) with both valves closed the actuator may show"),
       &S::leak_rate);
    fn(range("threshold_bands", "", 1.0, 1000.0, "CUSUM threshold, in readings' bands of p V(x1)"),
       &S::threshold_bands);
  }
  std::string validate() const { return validate_fields(*this); }
};

class TrackingMonitor {
 public:
  TrackingMonitor(const TrackingParams& t, const RationalityParams& r, const ControllerParams& c) noexcept;
  void reset() noexcept { run_ = 0, dir_ = 0, ref_ = -1.0, age_ = 0, creep_ = 0, sum_ = 0.0, sum_p_ = 0.0; }
  // Once per tick while the node acts on a reference (enabled, not safe): the latest sample
  // (position [m], pressure [Pa]) and target [m], and the command sent on the previous tick.
  // True: the fault holds.
  bool tick(double x1, double p, double x1_ref, bool supply, bool exhaust) noexcept;
  // An episode's limit [ticks] is the larger of the supply limit and the exhaust limit of its
  // target (the pressure left to vent falls towards the rest stop: no limit near it).
  int limit_ticks() const noexcept { return supply_limit_; }
  int exhaust_limit(double x1_ref) const noexcept;
  int run() const noexcept { return run_; }
  double max_ratio() const noexcept { return max_ratio_; }  // the longest episode so far, of its limit
  // The largest creep seen off the band (its smallest quarter's growth), of creep_rate x a quarter.
  double max_creep_ratio() const noexcept { return max_creep_; }
  // The largest force creep seen (its force change against the motion, of its threshold) while
  // the position moved away as the rule asks.
  double max_force_ratio() const noexcept { return max_force_; }
  int creep_ticks() const noexcept { return creep_; }
  enum class Rule : std::uint8_t { None, Stroke, Creep, Force };
  Rule last_rule() const noexcept { return rule_; }  // the rule of the latest trip
  bool creep_tripped() const noexcept { return rule_ == Rule::Creep || rule_ == Rule::Force; }

 private:
  int ticks_for(double w) const noexcept;  // time_margin x the stroke's air at flow w, + pipeline
  bool on_ = true;
  double band_, margin_, tol_, friction_, air_, rt0_, dt_;
  int pipeline_;
  ActuatorModel m_;
  Rationality probe_;  // its surest-flow bounds (no state of its own is used)
  int supply_limit_;
  int limit_ = 0;        // this episode's
  double max_ratio_ = 0;
  int run_ = 0;          // ticks commanded towards the target while off it, this episode
  int dir_ = 0;          // the episode's direction: +1 supply (below the target), -1 exhaust
  double ref_ = -1.0;    // the episode's target
  // Creep: the positions of the latest ticks of this episode (ring), its age, the confirming run.
  int quarter_, fpart_, ring_len_, confirm_;  // [ticks] (fpart_: the force creep's part, 0: off)
  double quarter_min_;  // [m] the growth of the error over a quarter that counts
  double force_min_;    // [m] force_rate x the force creep's part
  double force_band_;   // [N]
  // [m s/tick] running sums of the position (from the episode's first one), the latest 5
  // quarters + 1: a part's mean is the difference of two over its length.
  double ring_[5 * (kCreepWindowMax / 4) + kVel + 2] = {};
  double ring_p_[5 * (kCreepWindowMax / 4) + kVel + 2] = {};  // [Pa s/tick] the same for the pressure
  double sum_ = 0.0, x1_start_ = 0.0, sum_p_ = 0.0, p_start_ = 0.0;
  int pos_ = 0, age_ = 0, creep_ = 0;
  double max_creep_ = 0, max_force_ = 0;
  Rule rule_ = Rule::None;
};

class DriftMonitor {
 public:
  DriftMonitor(const DriftParams& d, const RationalityParams& r, const ControllerParams& c) noexcept;
  void reset() noexcept;
  void on_command(bool supply, bool exhaust) noexcept;
  // Once per tick; `fresh`: a new accepted in-range sample. True: the fault holds.
  bool tick(bool fresh, double x1, double p) noexcept;
  double cusum() const noexcept { return hi_ > lo_ ? hi_ : lo_; }  // [J]
  double max_ratio() const noexcept { return max_ratio_; }       // largest CUSUM / threshold so far

 private:
  bool on_ = true;
  ActuatorModel m_;
  double x1_band_, p_band_, k_, bands_;
  std::uint32_t closed_mask_;
  std::uint32_t open_hist_ = ~0u;  // bit 0: the latest command had a valve open
  bool have_ = false;
  double last_ = 0, hi_ = 0, lo_ = 0, max_ratio_ = 0;
};

}  // namespace clutchctl::node
