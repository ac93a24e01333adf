// The electropneumatic clutch actuator model of Langjord & Johansen (2011), eq (1):
// parameters and the algebraic functions shared by the plant and the controller.
// SI units throughout. Header-only, no allocation on any function used at run time.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

#include "model/fields.hpp"

namespace clutchctl {

// Mass flow [kg/s] of a volumetric flow [l/s] at standard conditions (101325 Pa, T0).
// Table II gives valve capacities as l/s; the paper's Umax is a mass flow.
inline double mass_flow_from_lps(double q_lps, double R, double T0) noexcept {
  return 101325.0 / (R * T0) * q_lps * 1e-3;
}

// Parameters of model (1) and Appendix A, described (units, limits) by for_each_field.
// Defaults: valveset I.
struct ActuatorModel {
  double A = 12.3e-3;
  double P0 = 1.095e5;
  double T0 = 293.0;
  double R = 288.0;
  double M = 10.0;
  double D = 2000.0;
  double V0 = 0.148e-3;
  double Kl = 4000.0;
  double Ml = 20000.0;
  double Ll = 500.0;
  double PS = 9.5e5;
  double x1_max = 0.025;

  // Every field once, with its unit and limits (model/fields.hpp).
  template <class F> static void for_each_field(F&& fn) {
    using namespace field;
    using S = ActuatorModel;
    // Physical limits, each well beyond any clutch actuator (a typo, not a design, and never a
    // value the integration cannot hold: Kl = 1e308 or A = 5e-324 ran to NaN): a piston of 1 cm^2
    // to 0.1 m^2, 1 g to 1 t, ambient 0.01-10 bar, 100 bar supply, a 0.1 m stroke (four times
    // the presets' 25 mm), a load up to 100 kN.
    fn(range("A", "m^2", 1e-4, 0.1, "piston area"), &S::A);
    fn(range("P0", "Pa", 1e3, 1e6, "ambient pressure"), &S::P0);
    fn(range("T0", "K", 150.0, 500.0, "air temperature"), &S::T0);
    fn(range("R", "J/(kg K)", 50.0, 5000.0, "gas constant of air"), &S::R);
    fn(range("M", "kg", 1e-3, 1e3, "piston mass"), &S::M);
    fn(range("D", "N s/m", 0.0, 1e6, "viscous damping"), &S::D);
    fn(range("V0", "m^3", 1e-7, 0.1, "chamber volume at x1 = 0"), &S::V0);
    fn(range("Kl", "N", 0.0, 1e5, "load characteristic Kl of fl = Kl (1 - exp(-Ll x1)) - Ml x1"), &S::Kl);
    fn(range("Ml", "N/m", 0.0, 1e7, "load characteristic Ml of fl"), &S::Ml);
    fn(range("Ll", "1/m", 1.0, 1e5, "load characteristic Ll of fl"), &S::Ll);
    fn(range("PS", "Pa", 0.0, 1e7, "supply pressure (above P0)", FieldInfo::kMinOpen), &S::PS);
    fn(range("x1_max", "m", 1e-4, 0.1, "upper dead stop (the lower one is at 0)"), &S::x1_max);
  }

  double V(double x1) const noexcept { return V0 + A * x1; }
  // fl and Fl given e = exp(-Ll x1), so that the controller tick takes one exp for both.
  double fl_exp(double x1, double e) const noexcept { return Kl * (1.0 - e) - Ml * x1; }
  double Fl_exp(double x1, double e) const noexcept { return Kl * (x1 + e / Ll) - 0.5 * Ml * x1 * x1; }
  double fl(double x1) const noexcept { return fl_exp(x1, std::exp(-Ll * x1)); }
  double dfl(double x1) const noexcept { return Kl * Ll * std::exp(-Ll * x1) - Ml; }
  // Antiderivative of fl, for the energy functions V2 and VC.
  double Fl(double x1) const noexcept { return Fl_exp(x1, std::exp(-Ll * x1)); }
  // Equilibrium accumulated air x3* at rest at x1*, eq (2) [J].
  double x3_star(double x1s) const noexcept { return V(x1s) / A * (fl(x1s) + A * P0); }
  // f(x1, x3) of eq (14): x2' = -f - (D/M) x2 [m/s^2].
  double f(double x1, double x3) const noexcept {
    return (fl(x1) - A * x3 / V(x1) + A * P0) / M;
  }

  // Empty string when valid, else a message naming the first bad field.
  std::string validate() const;
};

// Table II: the valves' rated flow at standard conditions, the paper's Umax [l/s]; the
// realistic plant's exhaust valve is rated higher.
constexpr double kValveFlowLps = 14.0;
constexpr double kExhaustValveFlowLps = 16.0;

// The paper's Umax [kg/s] for the air of model m.
inline double rated_umax(const ActuatorModel& m) noexcept {
  return mass_flow_from_lps(kValveFlowLps, m.R, m.T0);
}

inline std::string ActuatorModel::validate() const {
  const std::string e = validate_fields(*this);
  if (!e.empty()) return e;
  if (!(PS > P0)) return must_be("PS", "above P0", PS);
  return {};
}

// Appendix A / Table III: the load parameters differ between the two valvesets.
// Throws std::invalid_argument for anything but 1 or 2 (configure time only).
inline void check_valveset(int valveset) {
  if (valveset != 1 && valveset != 2)
    throw std::invalid_argument("valveset must be 1 or 2 (got " + std::to_string(valveset) + ")");
}

inline ActuatorModel valveset_model(int valveset) {
  check_valveset(valveset);
  ActuatorModel m;
  if (valveset == 2) {
    m.Kl = 5300.0;
    m.Ll = 700.0;
  }
  return m;
}

}  // namespace clutchctl
