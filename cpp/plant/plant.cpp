#include "plant/plant.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "plant/rk4.hpp"

namespace clutchctl {

std::string PlantParams::validate() const {
  const std::string e = validate_fields(*this);
  if (!e.empty()) return e;
  // Each valve holds at most one pending transition per period in a fixed queue.
  const double longest = dead_time + std::max({supply_open_delay, supply_close_delay,
                                               exhaust_open_delay, exhaust_close_delay});
  if (longest > double(kEventQueue - 4) * period)
    return must_be("dead_time", "such that dead_time + the longest valve delay <= 28 periods", dead_time);
  if (!(x1_init <= model.x1_max)) return must_be("x1_init", "in [0, model.x1_max]", x1_init);
  std::string t = friction.validate();
  if (t.empty()) t = supply_tank.validate(model.P0);
  return t;
}

PlantParams valveset_plant(int valveset, bool realistic) {
  PlantParams p;
  p.model = valveset_model(valveset);
  if (realistic) {
    p.flow = FlowModel::Orifice;
    p.umax_exhaust = mass_flow_from_lps(kExhaustValveFlowLps, p.model.R, p.model.T0);
    // Table II; for valveset II the midpoints of the printed ranges.
    p.supply_open_delay = p.exhaust_open_delay = valveset == 2 ? 0.9e-3 : 0.5e-3;
    p.supply_close_delay = p.exhaust_close_delay = valveset == 2 ? 2.3e-3 : 2.5e-3;
    // Table IV "input -> accumulated air" is the whole delay to an opening: the dead time is
    // what it adds to the opening time.
    p.dead_time = (valveset == 2 ? 5.0e-3 : 0.67e-3) - p.supply_open_delay;
  }
  return p;
}

Plant::Plant(const PlantParams& p) : p_(p), rhs_(p.model) {
  const std::string e = p.validate();
  if (!e.empty()) throw std::invalid_argument(e);
  const double k = p.kappa;
  b_crit_ = std::pow(2.0 / (k + 1.0), k / (k - 1.0));
  psi_max_ = std::sqrt(k) * std::pow(2.0 / (k + 1.0), (k + 1.0) / (2.0 * (k - 1.0)));
  psi_gain_ = 2.0 * k / (k - 1.0);
  psi_a_ = 2.0 / k;
  psi_b_ = (k + 1.0) / k;
  // Calibrated so that choked flow from the supply pressure is the valve's rated Umax.
  truck_ = p.friction.enabled || p.supply_tank.enabled;
  reset();
}

void Plant::apply_change(const PlantChange& c) noexcept {
  change_ = c;
  ActuatorModel m = p_.model;
  m.Kl *= c.Kl;
  m.Ml *= c.Ml;
  m.Ll *= c.Ll;
  rhs_ = ModelRhs(m);
  umax_supply_ = p_.umax_supply * c.supply_capacity;
  umax_exhaust_ = p_.umax_exhaust * c.exhaust_capacity;
  // Calibrated so that choked flow from the supply pressure is the valve's rated Umax.
  k_supply_ = umax_supply_ / (p_.model.PS * psi_max_);
  k_exhaust_ = umax_exhaust_ / (p_.model.PS * psi_max_);
  k_supply_ps_ = k_supply_ * p_.model.PS;
  supply_close_delay_ = p_.supply_close_delay * c.close_delay;
  exhaust_close_delay_ = p_.exhaust_close_delay * c.close_delay;
}

void Plant::set_changes(const ChangeSchedule& s) {
  std::string e = s.validate(p_.model.P0);
  double longest = 1.0;
  for (std::size_t i = 0; i < s.n; ++i) longest = std::max(longest, s.knots[i].c.close_delay);
  if (e.empty() && p_.dead_time + longest * std::max(p_.supply_close_delay, p_.exhaust_close_delay) >
                       double(kEventQueue - 4) * p_.period)
    e = "change schedule: dead_time + the longest closing delay after its change must be <= 28 periods";
  if (!e.empty()) throw std::invalid_argument(e);
  changes_ = s;
  change_cursor_ = 0;
  apply_change(changes_.at(time(), change_cursor_));
}

void Plant::reset() noexcept {
  change_cursor_ = 0;
  apply_change(changes_.at(0.0, change_cursor_));  // the identity without a schedule
  const double p0 = std::isnan(p_.p_init) ? p_.model.P0 : p_.p_init;
  set_state(State(p_.x1_init, p_.x2_init, p0 * p_.model.V(p_.x1_init)));
  m_in_ = m_out_ = m_comp_ = 0.0;
  pt_ = p_.supply_tank.p_init;
  ps_override_ = std::nan("");
  loaded_ = p_.supply_tank.enabled && governor(p_.supply_tank, false, pt_);
  k_ = 0;
  rng_.reseed(p_.seed);
}

void Plant::set_state(const State& x) noexcept {
  x_ = x;
  for (Valve& v : valve_) v = Valve{};
  if (truck_) settle();
}

namespace {
double quantise(double v, double q) noexcept { return q > 0.0 ? q * std::nearbyint(v / q) : v; }
}  // namespace

Measurement Plant::measure() noexcept {
  Measurement y{x_(0), pressure()};
  if (p_.x1_noise > 0.0) y.x1 += p_.x1_noise * rng_.normal();
  if (p_.p_noise > 0.0) y.p += p_.p_noise * rng_.normal();
  y.x1 = quantise(y.x1, p_.x1_quant);
  y.p = quantise(y.p, p_.p_quant);
  return y;
}

void Plant::flows(const State& x, bool supply, bool exhaust, double& in, double& out) const noexcept {
  flows_from(x, supply_pressure(), supply, exhaust, in, out);
}

// Mass flow through an orifice per upstream pressure and gain, from pressure ratio r.
double Plant::psi(double r) const noexcept {
  if (r <= b_crit_) return psi_max_;
  return std::sqrt(psi_gain_ * std::max(0.0, std::pow(r, psi_a_) - std::pow(r, psi_b_)));
}

template <bool S, bool E, bool O>
inline void Plant::flows_at(double p, double ps, double& in, double& out) const noexcept {
  // Venting cannot take the chamber below ambient, nor filling above supply.
  in = out = 0.0;
  if (S && p < ps) in = O ? k_supply_ * ps * psi(p / ps) : umax_supply_;
  if (E && p > p_.model.P0) out = O ? k_exhaust_ * p * psi(p_.model.P0 / p) : umax_exhaust_;
}

void Plant::flows_from(const State& x, double ps, bool supply, bool exhaust, double& in,
                       double& out) const noexcept {
  const double p = x(2) / rhs_.V(x(0));
  const bool o = p_.flow == FlowModel::Orifice;
  switch (int(supply) | int(exhaust) << 1 | int(o) << 2) {
    case 0: flows_at<false, false, false>(p, ps, in, out); break;
    case 1: flows_at<true, false, false>(p, ps, in, out); break;
    case 2: flows_at<false, true, false>(p, ps, in, out); break;
    case 3: flows_at<true, true, false>(p, ps, in, out); break;
    case 4: flows_at<false, false, true>(p, ps, in, out); break;
    case 5: flows_at<true, false, true>(p, ps, in, out); break;
    case 6: flows_at<false, true, true>(p, ps, in, out); break;
    default: flows_at<true, true, true>(p, ps, in, out); break;
  }
}

void Plant::schedule(Valve& v, bool open, double t) noexcept {
  if (open == v.commanded) return;
  v.commanded = open;
  // A later command that takes effect earlier supersedes what is still pending after it: a
  // pulse shorter than the valve's opening time never opens the valve.
  while (v.n > 0 && v.q[(v.head + v.n - 1) % kEventQueue].t >= t) --v.n;
  const bool state_after = v.n > 0 ? v.q[(v.head + v.n - 1) % kEventQueue].open : v.open;
  if (state_after == open || v.n == kEventQueue) return;
  v.q[(v.head + v.n) % kEventQueue] = Event{t, open};
  ++v.n;
}

void Plant::apply_due(Valve& v, double t) noexcept {
  while (v.n > 0 && v.q[v.head].t <= t + 1e-12) {
    v.open = v.q[v.head].open;
    v.head = (v.head + 1) % kEventQueue;
    --v.n;
  }
}

// One RK4 step on scalars: the arithmetic of the Eigen form x + h/6 (k1 + 2 k2 + 2 k3 + k4)
// with k = derivative(x, in - out), element by element in the same order.
template <bool S, bool E, bool O>
inline void Plant::rk4_scalar(double h, double& x1, double& x2, double& x3, double& m_in,
                              double& m_out) const noexcept {
  const ModelRhs& r = rhs_;
  const double ps = supply_pressure();  // model.PS unless a supply fault overrides it (no tank here)
  // Stage derivative at (y1, y2, y3): x2' into a, x3' into b, the flows into in, out.
  auto f = [&](double y1, double y2, double y3, double& a, double& b, double& in, double& out) noexcept {
    const double V = r.V(y1);
    flows_at<S, E, O>(y3 / V, ps, in, out);
    a = r.force(y1, y2, y3, V) / r.M;
    b = r.RT0 * (in - out);
  };
  const double c = 0.5 * h;
  double a1, a2, a3, a4, b1, b2, b3, b4, i1, i2, i3, i4, o1, o2, o3, o4;
  f(x1, x2, x3, a1, b1, i1, o1);
  const double y1 = x1 + c * x2, y2 = x2 + c * a1, y3 = x3 + c * b1;
  f(y1, y2, y3, a2, b2, i2, o2);
  const double z1 = x1 + c * y2, z2 = x2 + c * a2, z3 = x3 + c * b2;
  f(z1, z2, z3, a3, b3, i3, o3);
  const double u1 = x1 + h * z2, u2 = x2 + h * a3, u3 = x3 + h * b3;
  f(u1, u2, u3, a4, b4, i4, o4);
  x1 += rk4_increment(h, x2, y2, z2, u2);
  x2 += rk4_increment(h, a1, a2, a3, a4);
  x3 += rk4_increment(h, b1, b2, b3, b4);
  // The same weights on the flows, so that air in - air out = change of x3 / (R T0).
  m_in += rk4_increment(h, i1, i2, i3, i4);
  m_out += rk4_increment(h, o1, o2, o3, o4);
}

namespace {
// Dead stops: inelastic impacts, no penetration.
inline void dead_stops(double x1_max, double& x1, double& x2) noexcept {
  if (x1 < 0.0) {
    x1 = 0.0;
    x2 = std::max(x2, 0.0);
  } else if (x1 > x1_max) {
    x1 = x1_max;
    x2 = std::min(x2, 0.0);
  }
}
}  // namespace

template <bool S, bool E, bool O> void Plant::rk4_one(double h) noexcept {
  double x1 = x_(0), x2 = x_(1), x3 = x_(2), m_in = m_in_, m_out = m_out_;
  rk4_scalar<S, E, O>(h, x1, x2, x3, m_in, m_out);
  dead_stops(p_.model.x1_max, x1, x2);
  x_ = State(x1, x2, x3);
  m_in_ = m_in;
  m_out_ = m_out;
}

// Substeps j..n-1 of this period, their bounds computed as in step().
template <bool S, bool E, bool O> void Plant::rk4_substeps(int j, int n) noexcept {
  double x1 = x_(0), x2 = x_(1), x3 = x_(2), m_in = m_in_, m_out = m_out_;
  const double k = double(k_), T = p_.period, x1_max = p_.model.x1_max;
  double ta = (k + double(j) / n) * T;
  for (; j < n; ++j) {
    const double tb = (k + double(j + 1) / n) * T;
    rk4_scalar<S, E, O>(tb - ta, x1, x2, x3, m_in, m_out);
    dead_stops(x1_max, x1, x2);
    ta = tb;
  }
  x_ = State(x1, x2, x3);
  m_in_ = m_in;
  m_out_ = m_out;
}

void Plant::rk4(double h) noexcept {
  const bool o = p_.flow == FlowModel::Orifice;
  switch (int(valve_[0].open) | int(valve_[1].open) << 1 | int(o) << 2) {
    case 0: rk4_one<false, false, false>(h); break;
    case 1: rk4_one<true, false, false>(h); break;
    case 2: rk4_one<false, true, false>(h); break;
    case 3: rk4_one<true, true, false>(h); break;
    case 4: rk4_one<false, false, true>(h); break;
    case 5: rk4_one<true, false, true>(h); break;
    case 6: rk4_one<false, true, true>(h); break;
    default: rk4_one<true, true, true>(h); break;
  }
}

void Plant::step(ValveCommand cmd) noexcept {
  const double t0 = time();
  if (changes_.n > 0) apply_change(changes_.at(t0, change_cursor_));
  // schedule() ignores a command equal to the last one, the common case: tested here first.
  if (cmd.supply != valve_[0].commanded)
    schedule(valve_[0], cmd.supply, t0 + p_.dead_time + (cmd.supply ? p_.supply_open_delay : supply_close_delay_));
  if (cmd.exhaust != valve_[1].commanded)
    schedule(valve_[1], cmd.exhaust, t0 + p_.dead_time + (cmd.exhaust ? p_.exhaust_open_delay : exhaust_close_delay_));
  const int n = p_.substeps;
  if (!truck_) {
    // What the loop below does first (ta of substep 0 is t0); done here, it is a no-op there.
    if (valve_[0].n > 0) apply_due(valve_[0], t0);
    if (valve_[1].n > 0) apply_due(valve_[1], t0);
    // No valve switching inside the period (none pending, or the next one at its end or
    // later, as the loop below tests it for the last substep): every substep is one RK4 step
    // with the valves as they are, the common case, integrated without the event logic.
    bool quiet = true;
    if (valve_[0].n > 0 || valve_[1].n > 0) {
      const double ta = (double(k_) + double(n - 1) / n) * p_.period;
      const double tb = (double(k_) + double(n) / n) * p_.period;
      for (const Valve& v : valve_)
        if (v.n > 0 && !(v.q[v.head].t > ta + 1e-12 && !(v.q[v.head].t < tb - 1e-12))) quiet = false;
    }
    if (quiet) {
      const bool o = p_.flow == FlowModel::Orifice;
      switch (int(valve_[0].open) | int(valve_[1].open) << 1 | int(o) << 2) {
        case 0: rk4_substeps<false, false, false>(0, n); break;
        case 1: rk4_substeps<true, false, false>(0, n); break;
        case 2: rk4_substeps<false, true, false>(0, n); break;
        case 3: rk4_substeps<true, true, false>(0, n); break;
        case 4: rk4_substeps<false, false, true>(0, n); break;
        case 5: rk4_substeps<true, false, true>(0, n); break;
        case 6: rk4_substeps<false, true, true>(0, n); break;
        default: rk4_substeps<true, true, true>(0, n); break;
      }
      ++k_;
      return;
    }
  }
  for (int j = 0; j < n; ++j) {
    const double ta = (double(k_) + double(j) / n) * p_.period;
    const double tb = (double(k_) + double(j + 1) / n) * p_.period;
    // A valve switching inside a substep splits it there, so that the delays are exact for
    // any substep (only the accuracy of RK4 depends on it).
    double t = ta;
    while (true) {
      apply_due(valve_[0], t);
      apply_due(valve_[1], t);
      double end = tb;
      for (const Valve& v : valve_)
        if (v.n > 0 && v.q[v.head].t < end - 1e-12) end = v.q[v.head].t;
      if (truck_)
        advance_truck(end - t);
      else
        rk4(end - t);
      if (end >= tb) break;
      t = end;
    }
  }
  ++k_;
}

}  // namespace clutchctl
