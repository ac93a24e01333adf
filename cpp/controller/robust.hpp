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
// Each part can be switched off for an ablation. Real-time safe: fixed-size state, no
// allocation, no throw.
#pragma once

#include <Eigen/Core>
#include <array>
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

  static constexpr int kMaxWindow = 32;

  // The first six are ablation switches.
  template <class F> static void for_each_field(F&& fn) {
    using namespace field;
    using S = RobustParams;
    fn(plain("adapt_load", "RLS estimate of the load (else the model's Kl, Ml, Ll)"), &S::adapt_load);
    fn(plain("adapt_valves", "rated flows scaled by the air each fine pulse moved"), &S::adapt_valves);
    fn(plain("predict_delays", "close early by the air the valve still passes (else: at target)"),
       &S::predict_delays);
    fn(plain("fine", "fine pulses from rest (else: move and settle only)"), &S::fine);
    fn(plain("friction", "Coulomb friction in the estimate and the air targets"), &S::friction);
    fn(plain("learn_moving", "air targets corrected by the dynamic balance while the piston slides"),
       &S::learn_moving);
    fn(plain("valves", "the datasheet's valves"), &S::valves);
    fn(positive("fine_tol", "m", "fine pulses while |x1 - x1_ref| exceeds this, in the fine area"),
       &S::fine_tol);
    fn(positive("coarse_tol", "m", "the same outside the fine area"), &S::coarse_tol);
    fn(nonneg("fine_min", "m", "fine area: targets in [fine_min, fine_max]"), &S::fine_min);
    fn(range("fine_max", "m", 0.0, kNoLimit, "fine area, upper end", 0, "at least fine_min"), &S::fine_max);
    fn(range("rest_window", "periods", 2.0, kMaxWindow, "rest: the last n samples"), &S::rest_window);
    fn(positive("rest_band_x", "m", "rest: spread in position below this"), &S::rest_band_x);
    fn(positive("rest_band_p", "Pa", "rest: spread in pressure below this"), &S::rest_band_p);
    fn(nonneg("rest_curve", "m", "rest: ends minus middle of the window below this (no turning point); 0: off"),
       &S::rest_curve);
    fn(nonneg("rest_quiet", "s", "rest: no valve action for this long"), &S::rest_quiet);
    fn(range("forgetting", "", 0.5, 1.0, "RLS forgetting factor per rest point", FieldInfo::kMinOpen),
       &S::forgetting);
    fn(positive("force_noise", "N", "RLS: std of the static force balance at rest"), &S::force_noise);
    fn(positive("stuck_noise", "N", "RLS: the same at a rest after a pulse that did not move the piston"),
       &S::stuck_noise);
    fn(nonneg("friction_max", "N", "projection bound of the Coulomb friction estimate"), &S::friction_max);
    fn(nonneg("valve_gain_rate", "", "step of the rated-flow correction per pulse"), &S::valve_gain_rate);
    fn(range("valve_gain_min", "", 0.0, 1.0, "rated-flow correction, lower bound", FieldInfo::kMinOpen),
       &S::valve_gain_min);
    fn(range("valve_gain_max", "", 1.0, kNoLimit, "rated-flow correction, upper bound"), &S::valve_gain_max);
    fn(range("max_pulse", "periods", 1.0, 1000.0, "longest fine pulse"), &S::max_pulse);
    fn(range("max_fine_pulses", "", 0.0, 1000.0, "then only pulses that halve the error: no hunting"),
       &S::max_fine_pulses);
    fn(nonneg("friction_prior", "N", "prior std of the Coulomb friction estimate"), &S::friction_prior);
    fn(range("dyn_half", "periods", 2.0, (kMaxWindow - 1) / 2, "moving: half width of the velocity fit"),
       &S::dyn_half);
    fn(positive("dyn_noise", "N", "moving: std of one dynamic balance sample in the path's correction"),
       &S::dyn_noise);
    fn(range("dyn_every", "periods", 1.0, 1000.0, "moving: one dynamic balance sample per this many periods"),
       &S::dyn_every);
    fn(positive("dyn_v_min", "m/s", "moving: samples only above this speed (sliding friction)"),
       &S::dyn_v_min);
    fn(positive("pair_reach", "m", "fine: the first pulse of a pair goes at most this far past the target"),
       &S::pair_reach);
    fn(plain("stick_seen", "a reversal crosses the friction band only once a pulse was seen to stick"), &S::stick_seen);
    fn(range("pair_gain", "", 0.0, 1.0, "fine: no pair within the tolerance: the nearest if its residual is below this share of the error; 0: off"),
       &S::pair_gain);
    fn(range("land_rate", "", 0.0, 1.0, "sticking piston: share of a move's overshoot its direction's aim learns per move; 0: off"),
       &S::land_rate);
    fn(nonneg("land_min", "m", "sticking piston: moves longer than this learn and use the aim"), &S::land_min);
    fn(range("land_max", "m", 0.0, kNoLimit, "sticking piston: largest aim short of (or past) the target", 0,
             "at most land_min"), &S::land_max);
    fn(nonneg("sec_reach", "m", "fine: the last pulse's measured air per position sizes the next within this distance"),
       &S::sec_reach);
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
  LoadEstimate load(double x1_ref) const noexcept;
  // Start from a saved estimate (clutchd's state file): Kl, Ml, Ll, Fc clamped into load_range
  // (a non-finite one keeps its value), updates as given (p_std is derived, not read). The
  // covariance stays as it is (the prior after reset()): a clutch that changed while the
  // estimate was stored is relearned as fast as a new one.
  void set_load(const LoadEstimate& L) noexcept;
  double valve_gain(int i) const noexcept { return gain_[i]; }
  // Air IV aims at for x1_ref approached in direction d, x3*(x1_ref) of the estimate [J].
  double x3_target(double x1_ref, int d) const noexcept;

 private:
  using Vec4 = Eigen::Matrix<double, 4, 1>;
  using Mat4 = Eigen::Matrix<double, 4, 4>;
  double fl_hat(double x1) const noexcept;
  double slope(double x1, int d) const noexcept;
  double rate(int i, double p) const noexcept;        // x3 rate of valve i open [J/s]
  double open_time(int i, int n) const noexcept;      // physical open time of n periods [s]
  double in_flight(int i, double p) const noexcept;   // air valve i still passes if ended now [J]
  bool pipeline_busy() const noexcept;
  bool at_rest(double& x_avg, double& p_avg) const noexcept;
  void on_rest(double xa, double pa) noexcept;
  void plan(double xa, double pa, double e) noexcept;
  void rls(double x1, double p, int d, double noise) noexcept;  // noise: std [N]
  void learn_moving() noexcept;     // a dynamic balance sample from the window, if sliding
  void path_shape(double x1, double& f0, double& f1) const noexcept;
  void path_reset() noexcept;
  // Sets the estimate to v (Kl, Ml, Ll, Fc) projected into load_range; non-finite entries keep
  // the current value.
  void project(const double (&v)[4]) noexcept;
  double tol(double x1_ref) const noexcept;
  bool land_on() const noexcept;  // learn and use the moves' aim (a piston that sticks)

  ActuatorModel m_;
  RobustParams p_;
  OrificeFlow orifice_;
  double T_ = 1e-3, near_zero_ = 0.2e-3, umax_[2] = {0.0, 0.0};
  double open_lag_[2] = {0.0, 0.0}, close_lag_[2] = {0.0, 0.0};  // command to action [s]
  std::int64_t quiet_ticks_ = 0, event_ticks_ = 0;
  // The velocity fit's Savitzky-Golay weights (j^2 - m2, j^3 - r j for j = -dyn_half..dyn_half)
  // and norms, from dyn_half at construction.
  std::array<double, RobustParams::kMaxWindow> sg_q_{}, sg_t_{};
  double sg_S2_ = 1.0, sg_r_ = 0.0, sg_n2_ = 1.0, sg_n3_ = 1.0;

  // State.
  RobustMode mode_ = RobustMode::Settle;
  std::int64_t k_ = 0;
  int cmd_ = 0;                       // command at the valves now
  std::int64_t last_open_[2], last_close_[2];
  double ref_prev_ = 0.0;
  bool have_ref_ = false;
  int dir_ = 1;                       // direction of the last motion (friction)
  int move_dir_ = 0;
  int pulse_dir_ = 0, pulse_left_ = 0, pulse_valve_ = 0, fine_count_ = 0;
  int dyn_wait_ = 0;
  // The estimate's error along the current motion (direction bias_dir_, 0: none yet):
  // fl + Fc is off by bk_ (1 - exp(-Ll x1)) + bl_ Kl x1 exp(-Ll x1); pc_: its covariance
  // (00, 01, 11).
  double bk_ = 0.0, bl_ = 0.0, pc_[3] = {0.0, 0.0, 0.0};
  int bias_dir_ = 0;
  bool pair_pending_ = false;  // the last pulse was the first of a pair
  double pulse_pred_ = 0.0;           // air the last fine pulse was to move [J]; 0: none
  double rest_x3_ = 0.0, rest_x_ = 0.0;
  bool have_rest_ = false;
  // The last fine pulse's measured air per position, rest to rest [J/m] (0: none) and where
  // (midpoint of its two rests): the next pulse nearby is sized on it, not on the estimate's
  // slope; only on a piston that has not been seen to stick (stuck_seen_), as a stuck pulse's
  // air comes out in the next one's move.
  double sec_ = 0.0, sec_x_ = 0.0;
  bool stuck_seen_ = false;
  bool sec_on_ = false;  // a pulse to this target made the error worse: size by sec_
  // A piston that sticks freezes a move's overshoot (it stops where its swing turns, not at
  // the balance): per direction (up, down) how far short of the target moves aim [m].
  double land_[2] = {0.0, 0.0};
  bool long_move_ = false;  // the current target is more than land_min from where it was set
  int land_dir_ = 0;        // direction of the move whose first rest is pending (0: none)
  std::array<double, RobustParams::kMaxWindow> xb_{}, pb_{};
  int nb_ = 0, ib_ = 0;
  Vec4 th_;                           // Kl, Ml, Ll, Fc
  Mat4 P_;
  int updates_ = 0;
  double gain_[2] = {1.0, 1.0};
};

}  // namespace clutchctl
