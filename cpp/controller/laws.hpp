// The control laws of Langjord & Johansen (2011) as pure functions of the state estimate.
// Equation numbers are the paper's; docs/EQUATIONS.md lists the printing errors we
// correct (eq 10 uses M k z2; eq 36 uses - D k). Real-time safe: no allocation, no throw.
#pragma once

#include <cmath>

#include "model/actuator.hpp"

namespace clutchctl {

// Tuning of controllers I and II (Appendix A), described by for_each_field. beta2 = alpha2
// (eq 16) is not a free parameter.
struct Gains {
  double k = 382.0;
  double b = 10.0;
  double alpha1 = 400.0;
  double beta1 = 0.003;
  double lambda1 = 0.1;
  double alpha2 = 3.839;
  double lambda2 = 1.0;

  template <class F> static void for_each_field(F&& fn) {
    using namespace field;
    using S = Gains;
    // Tuning, not physics: bounds a thousand times beyond the presets either way, so that no
    // gain overflows the laws' products (alpha1 = 1e308 would).
    constexpr unsigned kOpen = FieldInfo::kMinOpen;
    fn(range("k", "1/s", 0.0, 1e6, "backstepping gain k", kOpen), &S::k);
    fn(range("b", "1/s", 0.0, 1e6, "backstepping gain b"), &S::b);
    fn(range("alpha1", "", 0.0, 1e7, "V1 weight on z1^2, eq (4)", kOpen), &S::alpha1);
    fn(range("beta1", "", 0.0, 1e4, "V1 weight on z2^2, eq (4)", kOpen), &S::beta1);
    fn(range("lambda1", "", 0.0, 1e4, "V1 weight on z3^2, eq (4)", kOpen), &S::lambda1);
    fn(range("alpha2", "", 0.0, 1e4, "V2 weight, eq (14) (beta2 = alpha2)", kOpen), &S::alpha2);
    fn(range("lambda2", "", 0.0, 1e4, "V2 weight on x~3^2, eq (14)", kOpen), &S::lambda2);
  }

  std::string validate() const { return validate_fields(*this); }
};

inline double sgn(double v) noexcept { return (v > 0.0) - (v < 0.0); }

// The terms of the laws that depend on the reference x1* only. Controller::step keeps them while
// x1* stays (the reference moves in steps, the tick runs every 1 ms); the functions of x1* alone
// below compute them on the spot, so both take the same arithmetic.
struct ReferenceTerms {
  double x1s;      // x1* [m]
  double V;        // V(x1*) [m^3]
  double x3_star;  // x3*(x1*), eq (2) [J]
  double Fl;       // Fl(x1*) [J]
};

inline ReferenceTerms reference_terms(const ActuatorModel& m, double x1s) noexcept {
  return {x1s, m.V(x1s), m.x3_star(x1s), m.Fl(x1s)};
}

// The terms at the measured position: one exp(-Ll x1) for fl and Fl.
struct PositionTerms {
  double x1;  // [m]
  double V;   // V(x1) [m^3]
  double fl;  // fl(x1) [N]
  double Fl;  // Fl(x1) [J]
};

inline PositionTerms position_terms(const ActuatorModel& m, double x1) noexcept {
  const double e = std::exp(-m.Ll * x1);
  return {x1, m.V(x1), m.fl_exp(x1, e), m.Fl_exp(x1, e)};
}

// ln(V(x1) / V(x1*)), shared by s (eq 17) and V2 (eq 14).
inline double log_volume_ratio(const PositionTerms& x, const ReferenceTerms& r) noexcept {
  return std::log(x.V / r.V);
}

// Backstepping coordinates, eqs (23), (27), (33), (35).
struct BacksteppingZ {
  double z1, z2, z3;
  double G;     // fl - D k z1 + A P0 - M k z2 [N]
  double phi2;  // V/A G: the virtual control for x3 [J]
};

inline BacksteppingZ backstepping_z(const ActuatorModel& m, const Gains& g, const PositionTerms& x, double x2,
                                    double x3, double x1s) noexcept {
  BacksteppingZ c{};
  c.z1 = x.x1 - x1s;
  c.z2 = x2 + g.k * c.z1;
  c.G = x.fl - m.D * g.k * c.z1 + m.A * m.P0 - m.M * g.k * c.z2;
  c.phi2 = x.V / m.A * c.G;
  c.z3 = x3 - c.phi2;
  return c;
}

inline BacksteppingZ backstepping_z(const ActuatorModel& m, const Gains& g, double x1, double x2,
                                    double x3, double x1s) noexcept {
  return backstepping_z(m, g, position_terms(m, x1), x2, x3, x1s);
}

// d(phi2)/dt along model (1), written in z (eq 36 with the - D k correction).
inline double phi2_dot(const ActuatorModel& m, const Gains& g, double x1, const BacksteppingZ& c) noexcept {
  const double k = g.k;
  const double VA = m.V(x1) / m.A;
  return (c.z2 - k * c.z1) * (c.G + VA * (m.dfl(x1) - m.D * k)) - k * c.z3 +
         m.M * k * VA * (k * k * c.z1 + m.D / m.M * c.z2);
}

// a(z) of eq (10): V1' = ... + lambda1 z3 (R T0 w - a(z)).
inline double a_of_z(const ActuatorModel& m, const Gains& g, double x1, const BacksteppingZ& c) noexcept {
  return -g.b * c.z3 - g.beta1 * m.A * c.z2 / (g.lambda1 * m.M * m.V(x1)) + phi2_dot(m, g, x1, c);
}

// Control Lyapunov function of controller I, eq (4).
inline double V1(const Gains& g, const BacksteppingZ& c) noexcept {
  return 0.5 * (g.alpha1 * c.z1 * c.z1 + g.beta1 * c.z2 * c.z2 + g.lambda1 * c.z3 * c.z3);
}

// Switching function of controller II, eq (17); log_v = ln(V(x1) / V(x1*)).
inline double s_of(const ActuatorModel& m, const Gains& g, double x3, double log_v, const ReferenceTerms& r) noexcept {
  return g.lambda2 * (x3 - r.x3_star) - g.alpha2 / m.M * log_v;
}

inline double s_of(const ActuatorModel& m, const Gains& g, double x1, double x3, double x1s) noexcept {
  const ReferenceTerms r = reference_terms(m, x1s);
  return s_of(m, g, x3, log_volume_ratio(position_terms(m, x1), r), r);
}

// Energy function of controller II, eq (14), with the integral in closed form:
// int_{x1*}^{x1} f(y, x3) dy = (Fl(x1) - Fl(x1*) - x3 ln(V(x1)/V(x1*)) + A P0 x~1) / M.
inline double V2(const ActuatorModel& m, const Gains& g, const PositionTerms& x, double x2, double x3,
                 double log_v, const ReferenceTerms& r) noexcept {
  const double x3e = x3 - r.x3_star;
  const double integral = (x.Fl - r.Fl - x3 * log_v + m.A * m.P0 * (x.x1 - r.x1s)) / m.M;
  return g.alpha2 * integral + 0.5 * g.alpha2 * x2 * x2 + 0.5 * g.lambda2 * x3e * x3e;
}

inline double V2(const ActuatorModel& m, const Gains& g, double x1, double x2, double x3, double x1s) noexcept {
  const PositionTerms x = position_terms(m, x1);
  const ReferenceTerms r = reference_terms(m, x1s);
  return V2(m, g, x, x2, x3, log_volume_ratio(x, r), r);
}

// Switched laws in units of Umax: +1 supply, 0 closed, -1 exhaust.
inline int w1_sign(const BacksteppingZ& c) noexcept { return static_cast<int>(-sgn(c.z3)); }  // eq (8)
inline int w2_sign(double s) noexcept { return static_cast<int>(-sgn(s)); }                  // eq (18)

}  // namespace clutchctl
