// Controller IV's parameters, its modes and its load estimate: what every part of IV
// (controller/robust/*.hpp) and the mode machine over them (controller/robust.hpp) share.
#pragma once

#include <cstdint>
#include <string>

#include "model/actuator.hpp"
#include "model/fields.hpp"
#include "model/valve_model.hpp"

namespace clutchctl {

struct RobustParams {
  bool adapt_load = true;
  bool adapt_valves = true;
  bool predict_delays = true;
  bool fine = true;
  bool friction = true;
  bool learn_moving = true;
  ValveBelief valves;  // valveset_controller: Table II
  double fine_tol = 0.05e-3;
  double coarse_tol = 0.3e-3;
  double fine_min = 2.0e-3;
  double fine_max = 8.0e-3;
  int rest_window = 10;
  double rest_band_x = 30e-6;
  double rest_band_p = 3000.0;
  // Without it 814 of 2128 rests on the tuning matrix were followed by a drift above 20 um
  // (turning points of a swing pass the spread test), with it 363. Its statistic's noise is
  // about 1.3x the position noise (4/3 for 10 samples): at 5 um about a quarter of a still
  // piston's windows fail it (the rest is found a tick later); raise it for a noisier sensor.
  double rest_curve = 8e-6;
  double rest_quiet = 2e-3;
  double forgetting = 0.98;
  double force_noise = 30.0;
  // A rest after a pulse that did not move the piston lies anywhere inside the stick band, not
  // at its edge as the balance assumes. Weighted like the others, such rests drove Ml onto its
  // bound and Fc to 400 N in truck cells of a validation matrix (up to 4.8 mm end errors).
  double stuck_noise = 75.0;
  double friction_max = 400.0;
  double valve_gain_rate = 0.5;
  double valve_gain_min = 0.6, valve_gain_max = 1.5;
  int max_pulse = 40;
  int max_fine_pulses = 6;
  // Of the order of a truck clutch's seal friction (150 N): with a prior std of 30 N the
  // estimate needed 5 or more rests to get there, and reversals meanwhile ignored the stick band.
  double friction_prior = 100.0;
  // Where the Coulomb friction estimate starts (and the prior's mean): a calibration's Fc (a
  // belief, node/calibration_file.cpp), else 0, the value before any rest was seen.
  double friction_init = 0.0;
  int dyn_half = 4;
  double dyn_noise = 100.0;
  int dyn_every = 2;
  double dyn_v_min = 40e-3;
  double pair_reach = 0.8e-3;
  double sec_reach = 0.5e-3;
  double pair_gain = 0.5;
  bool stick_seen = true;
  double land_rate = 0.3;
  double land_min = 1e-3;
  double land_max = 0.5e-3;
  // The rest estimator. 0: RLS with forgetting over every rest (eqs (IV.3)-(IV.4)); n >= 4:
  // the estimate that best fits the n rests of a stack and the prior together, re-linearised
  // at every rest, each rest's weight times `forgetting` per later rest (eq (IV.10)). In the
  // engage area exp(-Ll x1) is 0.02-0.1, so rests there barely determine Kl, Ml, Ll, and the
  // RLS, linearised in Ll once per rest, ran Ml onto its bound 0 in 25 of the tuning matrix's
  // 480 IV cells; a stack of 32 in none. Not the default: with it the CI gate of the reduced
  // matrix fails (worst limit cycle 1.385 mm against its 1.2 mm bound; docs/CONTROL.md, round 8).
  int rest_stack = 0;
  // (IV.10): the weight of the prior (the preset, or a calibration's belief; its RLS covariance)
  // against the stack's rests.
  double prior_weight = 1.0;
  // Hold re-plans only once its rest moved more than this [m] from the rest Hold was decided at.
  // Off (0), Hold re-plans from every still window: one that sensor noise carries across the
  // wake band (2x the tolerance), or a new plan of the same rest, starts a late fine pulse (a
  // pair on a truck's stick-slip piston, 0.5 mm per jump): round 9 of docs/CONTROL.md.
  double hold_wake = 0.0;
  // ... once Hold has lasted this long [s]: before, a new plan of the same rest may still land it.
  double hold_grace = 0.0;

  static constexpr int kMaxWindow = 32;
  static constexpr int kMaxStack = 32;

  template <class F> static void for_each_field(F&& fn) {
    using namespace field;
    using S = RobustParams;
    constexpr unsigned kAblation = FieldInfo::kAblation;  // the switches of the ablations
    fn(plain("adapt_load", "RLS estimate of the load (else the model's Kl, Ml, Ll)", kAblation), &S::adapt_load);
    fn(plain("adapt_valves", "rated flows scaled by the air each fine pulse moved", kAblation), &S::adapt_valves);
    fn(plain("predict_delays", "close early by the air the valve still passes (else: at target)", kAblation),
       &S::predict_delays);
    fn(plain("fine", "fine pulses from rest (else: move and settle only)", kAblation), &S::fine);
    fn(plain("friction", "Coulomb friction in the estimate and the air targets", kAblation), &S::friction);
    fn(plain("learn_moving", "air targets corrected by the dynamic balance while the piston slides", kAblation),
       &S::learn_moving);
    fn(plain("valves", "the datasheet's valves"), &S::valves);
    // Physical limits as for the model's (model/actuator.hpp): lengths within the 0.1 m stroke
    // limit, 10 bar, 100 kN, 1 s, 100 m/s; a correction step at most 10.
    constexpr double kX = 0.1, kP = 1e6, kF = 1e5, kT = 1.0, kV = 100.0, kGain = 10.0;
    fn(range("fine_tol", "m", 0.0, kX, "fine pulses while |x1 - x1_ref| exceeds this, in the fine area", FieldInfo::kMinOpen),
       &S::fine_tol);
    fn(range("coarse_tol", "m", 0.0, kX, "the same outside the fine area", FieldInfo::kMinOpen), &S::coarse_tol);
    fn(range("fine_min", "m", 0.0, kX, "fine area: targets in [fine_min, fine_max]"), &S::fine_min);
    fn(range("fine_max", "m", 0.0, kX, "fine area, upper end", 0, "at least fine_min, at most 0.1 m"), &S::fine_max);
    fn(range("rest_window", "periods", 2.0, kMaxWindow, "rest: the last n samples"), &S::rest_window);
    fn(range("rest_band_x", "m", 0.0, kX, "rest: spread in position below this", FieldInfo::kMinOpen), &S::rest_band_x);
    fn(range("rest_band_p", "Pa", 0.0, kP, "rest: spread in pressure below this", FieldInfo::kMinOpen), &S::rest_band_p);
    fn(range("rest_curve", "m", 0.0, kX, "rest: ends minus middle of the window below this (no turning point); 0: off"),
       &S::rest_curve);
    fn(range("rest_quiet", "s", 0.0, kT, "rest: no valve action for this long"), &S::rest_quiet);
    fn(range("forgetting", "", 0.5, 1.0, "rest estimator: the RLS's forgetting factor per rest; the stack's: the share of its weight a rest keeps per later rest", FieldInfo::kMinOpen),
       &S::forgetting);
    fn(range("force_noise", "N", 0.0, kF, "RLS: std of the static force balance at rest", FieldInfo::kMinOpen), &S::force_noise);
    fn(range("stuck_noise", "N", 0.0, kF, "RLS: the same at a rest after a pulse that did not move the piston", FieldInfo::kMinOpen),
       &S::stuck_noise);
    fn(range("friction_max", "N", 0.0, kF, "projection bound of the Coulomb friction estimate"), &S::friction_max);
    fn(range("valve_gain_rate", "", 0.0, kGain, "step of the rated-flow correction per pulse"), &S::valve_gain_rate);
    fn(range("valve_gain_min", "", 0.0, 1.0, "rated-flow correction, lower bound", FieldInfo::kMinOpen),
       &S::valve_gain_min);
    fn(range("valve_gain_max", "", 1.0, 100.0, "rated-flow correction, upper bound"), &S::valve_gain_max);
    fn(range("max_pulse", "periods", 1.0, 1000.0, "longest fine pulse"), &S::max_pulse);
    fn(range("max_fine_pulses", "", 0.0, 1000.0, "then only pulses that halve the error: no hunting"),
       &S::max_fine_pulses);
    fn(range("friction_prior", "N", 0.0, kF, "prior std of the Coulomb friction estimate"), &S::friction_prior);
    fn(range("friction_init", "N", 0.0, kF, "Coulomb friction the estimate starts from (a calibration's; 0: none known)"),
       &S::friction_init);
    fn(range("dyn_half", "periods", 2.0, (kMaxWindow - 1) / 2, "moving: half width of the velocity fit"),
       &S::dyn_half);
    fn(range("dyn_noise", "N", 0.0, kF, "moving: std of one dynamic balance sample in the path's correction", FieldInfo::kMinOpen),
       &S::dyn_noise);
    fn(range("dyn_every", "periods", 1.0, 1000.0, "moving: one dynamic balance sample per this many periods"),
       &S::dyn_every);
    fn(range("dyn_v_min", "m/s", 0.0, kV, "moving: samples only above this speed (sliding friction)", FieldInfo::kMinOpen),
       &S::dyn_v_min);
    fn(range("pair_reach", "m", 0.0, kX, "fine: the first pulse of a pair goes at most this far past the target", FieldInfo::kMinOpen),
       &S::pair_reach);
    fn(plain("stick_seen", "a reversal crosses the friction band only once a pulse was seen to stick"), &S::stick_seen);
    fn(range("pair_gain", "", 0.0, 1.0, "fine: no pair within the tolerance: the nearest if its residual is below this share of the error; 0: off"),
       &S::pair_gain);
    fn(range("land_rate", "", 0.0, 1.0, "sticking piston: share of a move's overshoot its direction's aim learns per move; 0: off"),
       &S::land_rate);
    fn(range("land_min", "m", 0.0, kX, "sticking piston: moves longer than this learn and use the aim"), &S::land_min);
    fn(range("land_max", "m", 0.0, kX, "sticking piston: largest aim short of (or past) the target", 0,
             "at most land_min"), &S::land_max);
    fn(range("sec_reach", "m", 0.0, kX, "fine: the last pulse's measured air per position sizes the next within this distance"),
       &S::sec_reach);
    fn(range("rest_stack", "", 0.0, kMaxStack, "rest estimator: 0 RLS with forgetting, eq (IV.4); n >= 4: the best fit of a stack of n rests and the prior, eq (IV.10)"),
       &S::rest_stack);
    // Up to a thousand times the rests' weight: beyond that the estimate would be the prior.
    fn(range("prior_weight", "", 0.0, 1e3, "stack (rest_stack): weight of the prior against the rests, eq (IV.10)",
             FieldInfo::kMinOpen),
       &S::prior_weight);
    fn(range("hold_wake", "m", 0.0, kX, "hold: re-plans only once the rest moved more than this from the one Hold was decided at; 0: from every still window"),
       &S::hold_wake);
    fn(range("hold_grace", "s", 0.0, kT, "hold: hold_wake applies once Hold has lasted this long (before, Hold re-plans from every still window)"),
       &S::hold_grace);
  }

  std::string validate() const;
};

enum class RobustMode : std::uint8_t { Settle = 0, Move = 1, Pulse = 2, Hold = 3, Release = 4 };
const char* to_string(RobustMode m) noexcept;

// The load estimate and its confidence.
struct LoadEstimate {
  double Kl = 0.0, Ml = 0.0, Ll = 0.0, Fc = 0.0;  // [N], [N/m], [1/m], [N]
  double p_std = 0.0;  // std of the equilibrium pressure it gives at the reference [Pa]
  int updates = 0;     // rest points used
};

// The ranges RobustCore projects its estimate of Kl, Ml, Ll, Fc onto (p_std and updates unused),
// from the model and the parameters: what a saved estimate must lie within to be restored.
struct LoadRange {
  LoadEstimate lo, hi;
};
LoadRange load_range(const ActuatorModel& m, const RobustParams& p) noexcept;

}  // namespace clutchctl
