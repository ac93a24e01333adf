// The truck preset and the plant integration used when friction or the supply tank is on. The
// paper and realistic plants never come here (Plant::step branches on the options), so their
// arithmetic is untouched.
//
// Stick/slip (Karnopp-type, exact): while stuck, x1 and x2 are held exactly (x2 == 0, only the
// air states are integrated) until the net non-friction force exceeds Fs; while sliding, the
// direction is fixed for the step, so friction is smooth inside every RK4 step. Both switching
// instants are located inside the step by bisection on the step length, and the step is split
// there, as valve events split substeps: breakaway where the force test first fails, rest where
// the velocity reaches zero (then the force test decides: stick, or slide the other way).
#include "plant/truck.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "plant/rk4.hpp"

namespace clutchctl {

PlantParams valveset_plant(int valveset, PlantPreset preset) {
  switch (preset) {
    case PlantPreset::Paper: return valveset_plant(valveset, false);
    case PlantPreset::Realistic: return valveset_plant(valveset, true);
    case PlantPreset::Truck: break;
    default: throw std::invalid_argument("unknown plant preset " + std::to_string(int(preset)));
  }
  PlantParams p = valveset_plant(valveset, true);
  p.umax_supply *= kTruckSupplyCapacity;
  p.umax_exhaust *= kTruckExhaustCapacity;
  p.x1_quant = p.model.x1_max / double(1 << kTruckPositionBits);
  p.p_quant = kTruckPressureStep;
  p.friction.enabled = true;
  p.supply_tank.enabled = true;
  p.supply_tank.p_init = p.model.PS;
  return p;
}

namespace {
// Events located per substep before the rest is integrated without looking for more (a bound
// on the work; a physical stick-slip cycle is far longer than a substep).
constexpr int kMaxEvents = 16;
// Bisection halvings: a 0.25 ms substep is resolved to ~2e-16 s.
constexpr int kBisect = 40;

// Net force on the piston other than friction [N]: pressure, ambient, load, model damping.
double net_force(const ModelRhs& r, const State& x) noexcept { return r.force(x(0), x(1), x(2), r.V(x(0))); }
}  // namespace

// One RK4 step of length h from the current state: chamber, piston (held if stuck), tank.
struct Plant::Piece {
  State x;
  double pt, m_in, m_out, m_comp;
};

Plant::Piece Plant::rk4_piece(double h, bool stuck, double dir) const noexcept {
  const ActuatorModel& m = p_.model;
  const FrictionParams& fr = p_.friction;
  const SupplyTankParams& tank = p_.supply_tank;
  const bool s = valve_[0].open, e = valve_[1].open;
  const double mdot_comp = loaded_ ? tank.w_compressor : 0.0;
  double in[4], out[4];
  struct Rate {
    State dx;
    double dpt;
  };
  auto f = [&](const State& x, double pt, int i) noexcept {
    flows_from(x, supply_from(pt), s, e, in[i], out[i]);
    Rate r;
    if (stuck) {
      r.dx(0) = r.dx(1) = 0.0;
    } else {
      r.dx(0) = x(1);
      const double ff = fr.enabled ? sliding_friction(fr, x(1), dir) : 0.0;
      r.dx(1) = (net_force(rhs_, x) + ff) / m.M;
    }
    r.dx(2) = rhs_.RT0 * (in[i] - out[i]);
    r.dpt = tank.enabled ? tank_rate(tank, m.R, m.T0, mdot_comp, in[i]) : 0.0;
    return r;
  };
  const Rate k1 = f(x_, pt_, 0);
  const Rate k2 = f(x_ + 0.5 * h * k1.dx, pt_ + 0.5 * h * k1.dpt, 1);
  const Rate k3 = f(x_ + 0.5 * h * k2.dx, pt_ + 0.5 * h * k2.dpt, 2);
  const Rate k4 = f(x_ + h * k3.dx, pt_ + h * k3.dpt, 3);
  Piece r;
  r.x = x_ + rk4_increment(h, k1.dx, k2.dx, k3.dx, k4.dx);
  if (stuck) r.x.head<2>() = x_.head<2>();  // exactly held, not x + 0
  r.pt = pt_ + rk4_increment(h, k1.dpt, k2.dpt, k3.dpt, k4.dpt);
  // The same weights on the flows, so that both mass balances close to rounding.
  r.m_in = rk4_increment(h, in[0], in[1], in[2], in[3]);
  r.m_out = rk4_increment(h, out[0], out[1], out[2], out[3]);
  r.m_comp = h * mdot_comp;
  return r;
}

void Plant::accept(const Piece& s) noexcept {
  x_ = s.x;
  pt_ = s.pt;
  m_in_ += s.m_in;
  m_out_ += s.m_out;
  m_comp_ += s.m_comp;
  if (p_.supply_tank.enabled) loaded_ = governor(p_.supply_tank, loaded_, pt_);
}

void Plant::settle() noexcept {
  stuck_ = false;
  dir_ = 0.0;
  if (!p_.friction.enabled) return;
  if (x_(1) != 0.0) {
    dir_ = x_(1) > 0.0 ? 1.0 : -1.0;
    return;
  }
  x_(1) = 0.0;  // +0, whatever zero it was
  const int d = breakaway(p_.friction, net_force(rhs_, x_), x_(0), p_.model.x1_max);
  stuck_ = d == 0;
  dir_ = double(d);
}

void Plant::advance_truck(double h) noexcept {
  const ActuatorModel& m = p_.model;
  const FrictionParams& fr = p_.friction;
  double left = h;
  for (int n = 0; left > 0.0; ++n) {
    const bool last = n == kMaxEvents;
    if (stuck_) {
      Piece s = rk4_piece(left, true, 0.0);
      const int d = breakaway(fr, net_force(rhs_, s.x), s.x(0), m.x1_max);
      if (d == 0 || last) {
        accept(s);
        return;
      }
      // Breakaway inside the step: the first instant the force test fails.
      double lo = 0.0, hi = left;
      for (int i = 0; i < kBisect; ++i) {
        const double mid = 0.5 * (lo + hi);
        const Piece t = rk4_piece(mid, true, 0.0);
        (breakaway(fr, net_force(rhs_, t.x), t.x(0), m.x1_max) != 0 ? hi : lo) = mid;
      }
      accept(rk4_piece(hi, true, 0.0));
      stuck_ = false;
      dir_ = double(d);
      left -= hi;
      continue;
    }
    Piece s = rk4_piece(left, false, dir_);
    const bool rests = fr.enabled && s.x(1) * dir_ <= 0.0 && !last;
    double used = left;
    if (rests) {
      // The velocity reaches zero inside the step: split there.
      double lo = 0.0, hi = left;
      for (int i = 0; i < kBisect; ++i) {
        const double mid = 0.5 * (lo + hi);
        (rk4_piece(mid, false, dir_).x(1) * dir_ > 0.0 ? lo : hi) = mid;
      }
      s = rk4_piece(hi, false, dir_);
      s.x(1) = 0.0;
      used = hi;
    }
    accept(s);
    // Dead stops: inelastic impacts, no penetration; at rest on a stop the force test decides.
    bool rest = rests;
    if (x_(0) < 0.0) {
      x_(0) = 0.0;
      if (x_(1) <= 0.0) rest = true;
    } else if (x_(0) > m.x1_max) {
      x_(0) = m.x1_max;
      if (x_(1) >= 0.0) rest = true;
    }
    if (!rest && fr.enabled && std::fabs(x_(1)) < fr.v_stick) {
      // Karnopp band: a piston slowing down through the band is at rest if it can stick.
      const double a = (net_force(rhs_, x_) + sliding_friction(fr, x_(1), dir_)) / m.M;
      rest = a * dir_ < 0.0 && breakaway(fr, net_force(rhs_, State(x_(0), 0.0, x_(2))), x_(0), m.x1_max) == 0;
    }
    if (rest) {
      x_(1) = 0.0;
      settle();
    }
    left -= used;
    if (!rests) return;
  }
}

}  // namespace clutchctl
