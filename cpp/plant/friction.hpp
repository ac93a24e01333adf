// Piston friction of the truck plant: Coulomb, static (stiction) with a Stribeck fall-off, and
// an optional viscous part on top of model.D. Pure force laws here; the exact stick/slip
// switching (Karnopp-type, events located inside the RK4 step) lives in Plant.
#pragma once

#include <cmath>
#include <string>

#include "model/fields.hpp"

namespace clutchctl {

// Defaults are the truck preset's values (off unless enabled). Why these numbers: a
// 125 mm clutch piston (A = 12.3e-3 m^2) with low-friction seals. Breakaway is taken 1/3
// above the running force (the vendor rule of thumb is 25-50 % more to start than to keep
// moving); the Coulomb part makes a hysteresis band of 2 Fc = 300 N, i.e. 2 Fc / A = 0.24 bar,
// about 6 % of the 5 kN clutch load, in the range the Fig. 4 measurements suggest. The
// velocity-proportional seal friction is already in model.D (2000 N s/m = 200 N at 0.1 m/s),
// so Fv adds nothing by default.
struct FrictionParams {
  bool enabled = false;
  double Fc = 150.0;
  double Fs = 200.0;
  double vs = 5e-3;
  double Fv = 0.0;
  double v_stick = 1e-5;

  template <class F> static void for_each_field(F&& fn) {
    using namespace field;
    using S = FrictionParams;
    fn(plain("enabled", "friction on (off: the paper's frictionless piston)"), &S::enabled);
    // Forces up to 100 kN (the load's limit, model.Kl), speeds up to 100 m/s.
    fn(range("Fc", "N", 0.0, 1e5, "Coulomb (sliding) friction"), &S::Fc);
    fn(range("Fs", "N", 0.0, 1e5, "static friction: the largest force held at rest, breakaway",
             0, ">= friction.Fc, at most 1e+05 N"),
       &S::Fs);
    fn(range("vs", "m/s", 1e-6, 100.0, "Stribeck velocity: friction falls from Fs to Fc over ~vs"), &S::vs);
    fn(range("Fv", "N s/m", 0.0, 1e6, "viscous friction on top of model.D"), &S::Fv);
    // Catches approaches to rest without a velocity crossing.
    fn(range("v_stick", "m/s", 0.0, 100.0,
             "Karnopp band: a decelerating piston slower than this sticks if the force test lets it",
             0, "in [0, friction.vs)"),
       &S::v_stick);
  }

  // Empty when valid (or off), else a message naming the field ("friction.Fs must be ...").
  std::string validate() const {
    if (!enabled) return {};
    const std::string e = validate_fields(*this, "friction.");
    if (!e.empty()) return e;
    if (!(Fs >= Fc)) return must_be("friction.Fs", ">= friction.Fc, at most 1e+05 N", Fs);
    if (!(v_stick < vs)) return must_be("friction.v_stick", "in [0, friction.vs)", v_stick);
    return {};
  }
};

// Sliding friction force [N] on a piston sliding in direction dir (+1 or -1) at velocity v:
// Fc + (Fs - Fc) exp(-(v/vs)^2) against dir, plus Fv v. The direction is fixed over a step (a
// velocity sign change is an event), so the force is smooth inside every RK4 step.
inline double sliding_friction(const FrictionParams& f, double v, double dir) noexcept {
  const double r = v / f.vs;
  return -dir * (f.Fc + (f.Fs - f.Fc) * std::exp(-r * r)) - f.Fv * v;
}

// The force test at rest: the direction the piston breaks away in under the net non-friction
// force F [N] at x1 (0: it stays stuck). A dead stop takes any force pushing into it.
inline int breakaway(const FrictionParams& f, double F, double x1, double x1_max) noexcept {
  if (F > f.Fs && x1 < x1_max) return 1;
  if (F < -f.Fs && x1 > 0.0) return -1;
  return 0;
}

}  // namespace clutchctl
