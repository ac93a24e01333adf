// Rationality monitoring of the sensor stream (docs/SAFETY.md, "Rationality monitoring"):
// plausibility against model (1), not trust in a valid frame. Three monitors on every accepted
// in-range sample, each with its own fault bit:
//  1. rate limits: a position or pressure change per tick that no force and no flow can make;
//  2. stuck-at / air balance: x3 = p V(x1) must move by at least the air the valves surely
//     moved (worst-case minimum flow over the command pipeline) and at most the air they may
//     have moved; a reading that does not (and did not change beyond its noise band) is stuck;
//  3. model consistency: an observer of x3 from the commanded valves and the nominal flow,
//     corrected slowly by the measurement, whose innovation stays above a threshold.
// Fixed-size state, no allocation, no throw, deterministic (plain double arithmetic).
#pragma once

#include <cstdint>
#include <string>

#include "controller/controller.hpp"
#include "model/fields.hpp"

namespace clutchctl::node {

// The monitors' bounds (units SI), described once for the configuration file
// (safety.rationality.<field>) and validate().
struct RationalityParams {
  bool enabled = true;             // on by default (docs/SAFETY.md: no false trip over the evaluation)
  double x1_band = 40e-6;          // [m] a reading's noise + quantisation band (6 sigma of 5 um + ECU step)
  double p_band = 2500.0;          // [Pa] same for the pressure (6 sigma of 200 Pa + the 1000 Pa step)
  double rate_margin = 1.5;        // factor on the model's largest rates
  // The surest flow: the orifice flow from the lowest supply pressure relied on, times this
  // capacity (the truck's valves: 0.88 of the rated 14 l/s).
  double flow_min_factor = 0.8;
  double flow_max_factor = 1.5;    // the valves' largest flow: this times the rated Umax
  double ps_min_fraction = 0.6;    // lowest supply pressure relied on: of model.PS (the truck tank measured down to 0.70)
  // Ticks from a valve command to its air in the sample: opening (dead time + opening delay +
  // the sample's delay) and closing (dead time + closing delay + the sample's delay).
  int open_pipeline_ticks = 6;
  int close_pipeline_ticks = 10;
  double friction_band = 600.0;    // [N] force a piston may hold at rest against (the truck: 2 x 200 N stiction)
  double stop_margin = 0.5e-3;     // [m] from a dead stop, where the stop may take any force
  int window_ticks = 24;           // air balance window (stuck-at)
  int confirm_ticks = 3;           // consecutive violations that set a stuck / balance fault
  double observer_gain = 0.1;      // measurement correction of the x3 observer per tick
  double observer_threshold = 40.0;  // [J] innovation |x3 - x3_hat| that counts
  int observer_ticks = 10;         // consecutive ticks above it that set the fault

  template <class F> static void for_each_field(F&& fn) {
    using namespace field;
    using S = RationalityParams;
    fn(plain("enabled", "rationality monitors on"), &S::enabled);
    // Bands and margins at most the stroke (0.1 m), 10 bar, the load's 100 kN: a wider band
    // switches the monitor off without saying so (enabled = false says so).
    fn(range("x1_band", "m", 0.0, 0.1, "position reading noise + quantisation band", FieldInfo::kMinOpen),
       &S::x1_band);
    fn(range("p_band", "Pa", 0.0, 1e6, "pressure reading noise + quantisation band", FieldInfo::kMinOpen),
       &S::p_band);
    fn(range("rate_margin", "", 1.0, 100.0, "factor on the model's largest position and pressure rates"),
       &S::rate_margin);
    fn(range("flow_min_factor", "", 0.0, 1.0, "surest valve flow, of the orifice flow from ps_min",
             FieldInfo::kMinOpen),
       &S::flow_min_factor);
    fn(range("flow_max_factor", "", 1.0, 100.0, "largest valve flow, of the rated Umax"), &S::flow_max_factor);
    fn(range("ps_min_fraction", "", 0.0, 1.0, "lowest supply pressure relied on, of model.PS",
             FieldInfo::kMinOpen),
       &S::ps_min_fraction);
    fn(range("open_pipeline_ticks", "", 0.0, 30.0, "ticks from an opening command to its air in the sample"),
       &S::open_pipeline_ticks);
    fn(range("close_pipeline_ticks", "", 0.0, 30.0, "ticks from a closing command to the end of its air"),
       &S::close_pipeline_ticks);
    fn(range("friction_band", "N", 0.0, 1e5, "force a piston may hold at rest against"), &S::friction_band);
    fn(range("stop_margin", "m", 0.0, 0.1, "distance from a dead stop where the stop may take any force"),
       &S::stop_margin);
    fn(range("window_ticks", "", 2.0, 64.0, "air balance window (stuck-at)"), &S::window_ticks);
    fn(range("confirm_ticks", "", 1.0, 1000.0, "consecutive violations that set a stuck fault"),
       &S::confirm_ticks);
    fn(range("observer_gain", "", 0.0, 1.0, "x3 observer correction per tick", FieldInfo::kMinOpen),
       &S::observer_gain);
    fn(range("observer_threshold", "J", 0.0, 1e6, "x3 observer innovation that counts", FieldInfo::kMinOpen),
       &S::observer_threshold);
    fn(range("observer_ticks", "", 1.0, 60000.0, "consecutive ticks above it that set the fault"),
       &S::observer_ticks);
  }
  std::string validate() const { return validate_fields(*this); }
};

class Rationality {
 public:
  static constexpr int kMaxWindow = 64;  // a power of two: the ring index is masked
  static_assert((kMaxWindow & (kMaxWindow - 1)) == 0, "kMaxWindow must be a power of two");

  Rationality(const RationalityParams& r, const ControllerParams& c) noexcept;

  // Forget the history (a sensor fault, a gap): the next sample starts afresh.
  void reset() noexcept;
  // The valve command sent this tick (what the plant integrates next period).
  void on_command(bool supply, bool exhaust) noexcept;
  // Once per tick; `fresh`: a new accepted, in-range sample (x1 [m], p [Pa]) arrived this tick.
  // Returns the fault:: bits set on this tick (the rationality bits only).
  std::uint16_t tick(bool fresh, double x1, double p) noexcept;

  // Diagnostics for tests and docs.
  double innovation() const noexcept { return innov_; }
  double max_innovation() const noexcept { return max_innov_; }  // largest |innovation| [J] so far
  // The surest mass flows [kg/s] into and out of a chamber at p (the reading's band against it):
  // the orifice law from the lowest supply pressure relied on, times flow_min_factor.
  double w_supply_min(double p) const noexcept;
  double w_exhaust_min(double p) const noexcept;

 private:
  struct Entry {
    double x1, p, pv, err;  // reading, x3 = p V(x1) [J], its error band [J]
    double lo, hi;          // cumulative air bounds R T0 m [J] up to this sample
    int gap;                // ticks since the sample before it (1: consecutive)
  };
  double w_nominal(bool s, bool e, double p) const noexcept;
  std::uint16_t rate(const Entry& now) const noexcept;
  std::uint16_t balance(const Entry& now) noexcept;
  bool held_force(double x_lo, double x_hi, double p_lo, double p_hi, int ticks, double stiffness) const noexcept;
  std::uint16_t observe(double pv, bool fresh) noexcept;

  RationalityParams r_;
  ActuatorModel m_;
  double dt_, rt0_, umax_, w_max_, ps_min_, v_max_, a_max_;
  std::uint32_t supply_hist_ = 0, exhaust_hist_ = 0;  // bit 0 = the latest sent command
  std::uint32_t open_mask_, close_mask_;
  double lo_ = 0, hi_ = 0;  // cumulative air bounds since reset [J]
  Entry ring_[kMaxWindow];
  // held_force's inertia and damping terms per window length i ticks (T = i dt): M 4 / T^2 +
  // D 2 / T, so that the at-rest check of each window needs no division.
  double hold_k_[kMaxWindow + 1];
  int count_ = 0, head_ = 0, since_sample_ = 0;
  int stuck_run_ = 0;
  double x3_hat_ = 0, innov_ = 0, max_innov_ = 0;
  bool observer_on_ = false;
  int observer_run_ = 0;
};

}  // namespace clutchctl::node
