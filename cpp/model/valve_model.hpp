// Compressible flow through a valve orifice (choked / subsonic): the law of the plant's orifice
// flow (plant.cpp), normalised to the choked flow, for controller IV's predictions.
// Header-only, real-time safe.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>

#include "model/actuator.hpp"
#include "model/fields.hpp"

namespace clutchctl {

// Compressible orifice flow per upstream pressure, normalised so that choked flow is 1.
class OrificeFlow {
 public:
  explicit OrificeFlow(double kappa = 1.4) noexcept
      : k_(kappa),
        b_crit_(std::pow(2.0 / (kappa + 1.0), kappa / (kappa - 1.0))),
        psi_max_(std::sqrt(kappa) *
                 std::pow(2.0 / (kappa + 1.0), (kappa + 1.0) / (2.0 * (kappa - 1.0)))) {}
  // Flow at downstream/upstream pressure ratio r, as a fraction of the choked flow.
  double fraction(double r) const noexcept {
    if (r <= b_crit_) return 1.0;
    if (r >= 1.0) return 0.0;
    return std::sqrt(2.0 * k_ / (k_ - 1.0) *
                     std::max(0.0, std::pow(r, 2.0 / k_) - std::pow(r, (k_ + 1.0) / k_))) /
           psi_max_;
  }

 private:
  double k_, b_crit_, psi_max_;
};

// What controller IV knows of the valves (a datasheet, not the plant): it may differ from the
// simulated plant, and the rated flows are adapted online.
struct ValveBelief {
  bool orifice = false;
  double umax_supply = 0.0;
  double umax_exhaust = 0.0;
  double kappa = 1.4;
  double dead_time = 0.0;
  double supply_open_delay = 0.0, supply_close_delay = 0.0;
  double exhaust_open_delay = 0.0, exhaust_close_delay = 0.0;

  template <class F> static void for_each_field(F&& fn) {
    using namespace field;
    using S = ValveBelief;
    fn(plain("orifice", "compressible orifice flow (else the ideal +-Umax)"), &S::orifice);
    // The plant's limits (plant/plant.hpp): up to 1 kg/s, delays up to 0.1 s.
    fn(range("umax_supply", "kg/s", 0.0, 1.0, "rated (choked) supply flow; 0: the model's rated_umax"),
       &S::umax_supply);
    fn(range("umax_exhaust", "kg/s", 0.0, 1.0, "rated (choked) exhaust flow; 0: as the supply"), &S::umax_exhaust);
    fn(range("kappa", "", 1.0, 2.0, "ratio of specific heats", FieldInfo::kMinOpen | FieldInfo::kMaxOpen),
       &S::kappa);
    fn(range("dead_time", "s", 0.0, 0.1, "command to valve action, both valves"), &S::dead_time);
    fn(range("supply_open_delay", "s", 0.0, 0.1, "supply valve opening time"), &S::supply_open_delay);
    fn(range("supply_close_delay", "s", 0.0, 0.1, "supply valve closing time"), &S::supply_close_delay);
    fn(range("exhaust_open_delay", "s", 0.0, 0.1, "exhaust valve opening time"), &S::exhaust_open_delay);
    fn(range("exhaust_close_delay", "s", 0.0, 0.1, "exhaust valve closing time"), &S::exhaust_close_delay);
  }

  std::string validate() const { return validate_fields(*this); }
};

// Table II of the paper (valveset II: the midpoints of the printed ranges) and Table IV's input
// to accumulated-air delay, which is the dead time plus the opening delay; exhaust rated 16 l/s.
inline ValveBelief table2_valves(int valveset, double R, double T0) noexcept {
  ValveBelief v;
  v.orifice = true;
  v.umax_supply = mass_flow_from_lps(kValveFlowLps, R, T0);
  v.umax_exhaust = mass_flow_from_lps(kExhaustValveFlowLps, R, T0);
  v.supply_open_delay = v.exhaust_open_delay = valveset == 2 ? 0.9e-3 : 0.5e-3;
  v.supply_close_delay = v.exhaust_close_delay = valveset == 2 ? 2.3e-3 : 2.5e-3;
  v.dead_time = (valveset == 2 ? 5.0e-3 : 0.67e-3) - v.supply_open_delay;
  return v;
}

}  // namespace clutchctl
