// Two baseline controllers of on/off-valve pneumatics, for comparison with I-IV (docs/BASELINES.md):
//
//  * PID: the common industrial cascade. A position PID (derivative on the filtered velocity,
//    clamped integral with conditional integration) gives a pressure demand on top of the
//    feed-forward of the equilibrium pressure p_eq(x1_ref) = P0 + fl(x1_ref) / A (eq 22 at rest);
//    the pressure error sets the duty of a PWM frame of whole periods (supply for a positive
//    duty, exhaust for a negative one, nothing inside a pressure dead zone).
//  * SMC: sliding mode for solenoid valves after Nguyen, Leavitt, Jabbari & Bobrow, "Accurate
//    sliding-mode control of pneumatic systems using low-cost solenoid valves", IEEE/ASME Trans.
//    Mechatronics 12(2), 2007: a surface linear in the tracking error and its first two
//    derivatives, the second one (the force imbalance) written as the chamber pressure's offset
//    from the equilibrium pressure at the reference (the equivalent control of a closed chamber
//    at rest is "valves closed at p_eq"), s = x2_hat + lambda (x1 - x1_ref) + kpress (p - p_eq).
//    A boundary layer |s| <= phi holds both valves closed, and a valve once open stays open until
//    |s| falls below phi_off <= phi (hysteresis): on/off valves cannot chatter at 1 kHz.
//
// Both give +1 / 0 / -1 to the shared valve timing guard of Controller::step. Real-time safe:
// fixed-size state, no allocation, no throw, deterministic.
#pragma once

#include <string>

#include "model/actuator.hpp"
#include "model/fields.hpp"

namespace clutchctl {

// Defaults: the valveset I preset (valveset_controller).
struct PidParams {
  double kp = 2e7;
  double ki = 0.0;
  double kd = 0.0;
  double i_max = 0.5e5;
  int frame = 20;
  double duty_gain = 1.5e-5;
  double p_dead = 8000.0;

  static constexpr int kMaxFrame = 100;

  template <class F> static void for_each_field(F&& fn) {
    using namespace field;
    using S = PidParams;
    // Bounds far beyond the presets (1 bar of demand per 1 um of error; pressures up to 100 bar)
    // that keep every product finite.
    fn(range("kp", "Pa/m", 0.0, 1e11, "pressure demand per position error"), &S::kp);
    fn(range("ki", "Pa/(m s)", 0.0, 1e13, "pressure demand per integrated position error"), &S::ki);
    fn(range("kd", "Pa s/m", 0.0, 1e10, "pressure demand per velocity, on the filtered velocity"), &S::kd);
    fn(range("i_max", "Pa", 0.0, 1e7, "clamp of the integral term"), &S::i_max);
    fn(range("frame", "periods", 1.0, kMaxFrame, "PWM frame"), &S::frame);
    fn(range("duty_gain", "1/Pa", 0.0, 1e-2, "duty (fraction of a frame) per pressure error", FieldInfo::kMinOpen),
       &S::duty_gain);
    fn(range("p_dead", "Pa", 0.0, 1e7, "no pulse while |p_ref - p| is below this"), &S::p_dead);
  }

  std::string validate() const { return validate_fields(*this); }
};

struct SmcParams {
  double lam = 1000.0;
  // A / D = 6e-6 would be the velocity that pressure offset drives against the damping.
  double kpress = 4e-5;
  double phi = 0.4;
  double phi_off = 0.4;

  template <class F> static void for_each_field(F&& fn) {
    using namespace field;
    using S = SmcParams;
    // Velocities on the surface up to 100 m/s, the plausible |x2| (ControllerParams).
    fn(range("lam", "1/s", 0.0, 1e6, "surface: weight of the position error", FieldInfo::kMinOpen), &S::lam);
    fn(range("kpress", "m/(s Pa)", 0.0, 1e-1, "surface: weight of p - p_eq(x1_ref)"), &S::kpress);
    fn(range("phi", "m/s", 0.0, 100.0, "boundary layer: valves closed while |s| <= phi"), &S::phi);
    fn(range("phi_off", "m/s", 0.0, 100.0, "an open valve closes once |s| < phi_off (<= phi)", 0,
             "in [0, phi]"),
       &S::phi_off);
  }

  std::string validate() const {
    const std::string e = validate_fields(*this);
    if (!e.empty()) return e;
    if (!(phi_off <= phi)) return must_be("phi_off", "in [0, phi]", phi_off);
    return {};
  }
};

// Equilibrium pressure at rest at x1 under the model's load, eq (22) [Pa abs].
inline double p_equilibrium(const ActuatorModel& m, double x1) noexcept {
  return m.P0 + m.fl(x1) / m.A;
}

// What a baseline wants this period: the valve command and whether it is in its hold zone.
struct BaselineWant {
  int w = 0;           // +1 supply, 0 closed, -1 exhaust
  bool hold = false;   // in the hold zone (pressure dead zone / boundary layer)
  double s = 0.0;      // SMC: the sliding variable [m/s]; PID: the pressure error [Pa]
};

class PidCore {
 public:
  PidCore() = default;
  PidCore(const ActuatorModel& m, const PidParams& p, double period) noexcept
      : m_(m), p_(p), T_(period) {}
  void reset() noexcept { integ_ = 0.0; refuse(); }
  // A refused period: the frame restarts at the next trusted sample; the integral is kept.
  void refuse() noexcept { slot_ = 0; n_on_ = 0; dir_ = 0; hold_ = false; }
  BaselineWant want(double x1, double x2_hat, double p, double x1_ref) noexcept;
  double integral() const noexcept { return integ_; }

 private:
  ActuatorModel m_;
  PidParams p_;
  double T_ = 1e-3;
  double integ_ = 0.0;   // integral term [Pa]
  int slot_ = 0;         // period within the PWM frame
  int n_on_ = 0, dir_ = 0;  // this frame's pulse: length [periods] and direction
  bool hold_ = false;
};

class SmcCore {
 public:
  SmcCore() = default;
  SmcCore(const ActuatorModel& m, const SmcParams& p) noexcept : m_(m), p_(p) {}
  void reset() noexcept { w_ = 0; }
  void refuse() noexcept { w_ = 0; }
  BaselineWant want(double x1, double x2_hat, double p, double x1_ref) noexcept;

 private:
  ActuatorModel m_;
  SmcParams p_;
  int w_ = 0;  // the law's last wish (hysteresis)
};

}  // namespace clutchctl
