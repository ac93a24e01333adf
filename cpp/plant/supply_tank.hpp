// The supply tank of the truck plant: the supply valve draws from a tank whose pressure droops
// with the air used and recovers through a governed compressor. Pure functions here; the tank
// pressure is a plant state integrated with the chamber in Plant's RK4 step.
#pragma once

#include <cmath>
#include <string>

#include "model/actuator.hpp"  // mass_flow_from_lps
#include "model/fields.hpp"

namespace clutchctl {

// Defaults are the truck preset's values (off unless enabled); all pressures ABSOLUTE.
// Governor: the common air-brake band of 100 psi cut-in / 125 psi cut-out gauge (6.9 / 8.6 bar
// gauge) is 7.9 / 9.6 bar absolute; the paper's 9.5 bar supply sits near its top, where the
// tank starts. Tank: a 20 l auxiliary reservoir. Compressor: a two-cylinder truck compressor is
// rated ~13 cfm displacement (6.2 l/s) at 1250 rpm; 4 l/s of free air delivered (volumetric
// efficiency ~65 % at 8 bar) reaches this tank, i.e. 0.2 bar/s recovery.
struct SupplyTankParams {
  bool enabled = false;
  double V = 0.02;
  double p_init = 9.5e5;
  double cut_in = 7.9e5;
  double cut_out = 9.6e5;
  double w_compressor = mass_flow_from_lps(4.0, 288.0, 293.0);

  static constexpr const char* kAboveP0 = "above model.P0, at most 1e+07 Pa";

  template <class F> static void for_each_field(F&& fn) {
    using namespace field;
    using S = SupplyTankParams;
    // A tank of 10 cm^3 to 10 m^3, pressures up to 100 bar (model.PS's limit), a compressor up
    // to 1 kg/s.
    fn(plain("enabled", "tank on (off: the supply is model.PS)"), &S::enabled);
    fn(range("V", "m^3", 1e-5, 10.0, "tank volume"), &S::V);
    fn(range("p_init", "Pa", 0.0, 1e7, "tank pressure at reset, absolute", FieldInfo::kMinOpen, kAboveP0),
       &S::p_init);
    fn(range("cut_in", "Pa", 0.0, 1e7, "the governor loads the compressor at or below this, absolute",
             FieldInfo::kMinOpen, kAboveP0),
       &S::cut_in);
    fn(range("cut_out", "Pa", 0.0, 1e7, "the governor unloads the compressor at or above this, absolute",
             FieldInfo::kMinOpen, "above supply_tank.cut_in, at most 1e+07 Pa"),
       &S::cut_out);
    fn(range("w_compressor", "kg/s", 0.0, 1.0, "compressor delivery when loaded"), &S::w_compressor);
  }

  // Empty when valid (or off), else a message naming the field; P0 is the ambient pressure [Pa].
  std::string validate(double P0) const {
    if (!enabled) return {};
    const std::string e = validate_fields(*this, "supply_tank.");
    if (!e.empty()) return e;
    if (!(p_init > P0)) return must_be("supply_tank.p_init", kAboveP0, p_init);
    if (!(cut_in > P0)) return must_be("supply_tank.cut_in", kAboveP0, cut_in);
    if (!(cut_out > cut_in)) return must_be("supply_tank.cut_out", "above supply_tank.cut_in, at most 1e+07 Pa", cut_out);
    return {};
  }
};

// Isothermal tank: dPt/dt = R T0 (mdot_compressor - mdot_supply) / Vt [Pa/s].
inline double tank_rate(const SupplyTankParams& t, double R, double T0, double mdot_compressor,
                        double mdot_supply) noexcept {
  return R * T0 * (mdot_compressor - mdot_supply) / t.V;
}

// Governor with hysteresis: whether the compressor is loaded after seeing tank pressure pt.
inline bool governor(const SupplyTankParams& t, bool loaded, double pt) noexcept {
  if (loaded && pt >= t.cut_out) return false;
  if (!loaded && pt <= t.cut_in) return true;
  return loaded;
}

}  // namespace clutchctl
