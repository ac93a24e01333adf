// The truck plant: exact stick/slip friction, the supply tank and its governor, the truck
// preset's valves and sensors, and that the paper and realistic plants are untouched.
#include <algorithm>
#include <cstring>
#include <vector>

#include "check.hpp"
#include "plant/truck.hpp"
#include "sim/closed_loop.hpp"

#include "alloc_counter.hpp"

using namespace clutchctl;

namespace {
constexpr ValveCommand kClosed{false, false}, kSupply{true, false}, kExhaust{false, true};

// Net force other than friction on a piston at rest at x1 with pressure p [N].
double rest_force(const ActuatorModel& m, double x1, double p) { return m.A * (p - m.P0) - m.fl(x1); }
// The pressure that puts net force F on a piston at rest at x1 [Pa].
double pressure_for(const ActuatorModel& m, double x1, double F) { return m.P0 + (m.fl(x1) + F) / m.A; }

// The paper plant with the truck friction, at rest at x1 under net force F.
PlantParams friction_plant(double x1, double F) {
  PlantParams pp = valveset_plant(1);
  pp.friction.enabled = true;
  pp.x1_init = x1;
  pp.p_init = pressure_for(pp.model, x1, F);
  return pp;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// A slow pressure ramp up to x_top and back down: ideal valves of tiny capacity, held open.
// Returns the pressure difference between the rising and the falling branch at position x.
struct Ramp {
  std::vector<double> x_up, p_up, x_dn, p_dn;
  double p_at(const std::vector<double>& xs, const std::vector<double>& ps, double x) const {
    for (std::size_t i = 1; i < xs.size(); ++i)
      if ((xs[i - 1] - x) * (xs[i] - x) <= 0.0 && xs[i] != xs[i - 1])
        return ps[i - 1] + (ps[i] - ps[i - 1]) * (x - xs[i - 1]) / (xs[i] - xs[i - 1]);
    return std::nan("");
  }
  double width(double x) const { return p_at(x_up, p_up, x) - p_at(x_dn, p_dn, x); }
};
Ramp slow_ramp(PlantParams pp, double umax, double x_top) {
  pp.flow = FlowModel::Ideal;
  pp.supply_tank.enabled = false;
  pp.dead_time = pp.supply_open_delay = pp.supply_close_delay = 0.0;
  pp.exhaust_open_delay = pp.exhaust_close_delay = 0.0;
  pp.umax_supply = pp.umax_exhaust = umax;
  Plant plant(pp);
  Ramp r;
  bool up = true;
  for (int k = 0; k < 400000; ++k) {
    const double x1 = plant.state()(0);
    if (up && x1 > x_top) up = false;
    if (!up && plant.pressure() <= pp.model.P0) break;
    (up ? r.x_up : r.x_dn).push_back(x1);
    (up ? r.p_up : r.p_dn).push_back(plant.pressure());
    plant.step(up ? kSupply : kExhaust);
  }
  return r;
}
}  // namespace

TEST_CASE("exact stick: below Fs the piston stands bit-still for 10 s, no creep, no chatter") {
  for (double frac : {0.0, 0.8, -0.8, 0.999, -0.999})
    for (double x1 : {2e-3, 10e-3}) {
      PlantParams pp = friction_plant(x1, frac * FrictionParams{}.Fs);
      Plant plant(pp);
      const State x0 = plant.state();
      bool still = plant.stuck();
      for (int k = 0; k < 10000; ++k) {
        plant.step(kClosed);
        still = still && plant.stuck() && same_bits(plant.state()(0), x0(0)) &&
                same_bits(plant.state()(1), 0.0) && same_bits(plant.state()(2), x0(2));
      }
      CHECK(still);
    }
}

TEST_CASE("breakaway at Fs: slightly above moves, slightly below does not") {
  const double Fs = FrictionParams{}.Fs;
  for (double x1 : {3e-3, 12e-3}) {
    Plant below(friction_plant(x1, 0.999 * Fs)), above(friction_plant(x1, 1.001 * Fs));
    Plant pulled(friction_plant(x1, -1.001 * Fs)), pushed(friction_plant(x1, 1.2 * Fs));
    CHECK(below.stuck());
    CHECK(!above.stuck() && !pulled.stuck());
    for (int k = 0; k < 50; ++k) {
      below.step(kClosed);
      above.step(kClosed);
      pulled.step(kClosed);
      pushed.step(kClosed);
    }
    CHECK(below.state()(0) == x1);
    // 0.2 N over Fs: the damping D keeps it slow, the load spring soon takes the 0.2 N, and
    // it sticks again a little further on.
    CHECK(above.state()(0) > x1);
    CHECK(pulled.state()(0) < x1);
    CHECK(above.stuck() && pulled.stuck());
    // 40 N over: a real step (Stribeck: sliding, the friction falls towards Fc).
    CHECK(pushed.state()(0) > x1 + 40.0 / 4e5);
  }
}

TEST_CASE("a free oscillation loses 2 Fc per half cycle and sticks for good, without chatter") {
  // Released 1.5 kN off balance with the valves closed: it rings, each reversal located, then
  // sticks within the static band.
  PlantParams pp = friction_plant(8e-3, 1500.0);
  Plant plant(pp);
  int reversals = 0, stick_events = 0;
  double prev_v = 0.0;
  bool was_stuck = plant.stuck();
  for (int k = 0; k < 2000; ++k) {
    plant.step(kClosed);
    const double v = plant.state()(1);
    reversals += (v > 0.0 && prev_v < 0.0) || (v < 0.0 && prev_v > 0.0);
    if (v != 0.0) prev_v = v;
    stick_events += plant.stuck() && !was_stuck;
    was_stuck = plant.stuck();
  }
  CHECK(plant.stuck());
  CHECK(plant.state()(1) == 0.0);
  CHECK(stick_events == 1);
  CHECK(reversals <= 6);
  const ActuatorModel& m = pp.model;
  CHECK(std::fabs(rest_force(m, plant.state()(0), plant.pressure())) <= pp.friction.Fs);
}

TEST_CASE("stick/slip events are located inside the step: the substep hardly matters") {
  // Pressure rising through breakaway, sliding, sticking again: the rest position does not
  // depend on the RK4 grid beyond RK4's own error.
  double rest[3];
  int i = 0;
  for (int sub : {1, 4, 32}) {
    PlantParams pp = friction_plant(6e-3, 0.5 * FrictionParams{}.Fs);
    pp.substeps = sub;
    pp.umax_supply = 1e-3;
    Plant plant(pp);
    for (int k = 0; k < 40; ++k) plant.step(kSupply);
    for (int k = 0; k < 400; ++k) plant.step(kClosed);
    CHECK(plant.stuck());
    rest[i++] = plant.state()(0);
  }
  CHECK(rest[0] > 6e-3 + 0.3e-3);
  CHECK_CLOSE(rest[0], rest[2], 0.0, 0.2e-6);
  CHECK_CLOSE(rest[1], rest[2], 0.0, 0.02e-6);
}

TEST_CASE("hysteresis of a quasi-static ramp: 2 Fc / A between the branches") {
  const ActuatorModel m;
  // Coulomb only (Fs = Fc): the loop width is 2 Fc / A plus the damping D v of the slow ramp
  // (~1 mm/s here: 2 D v / A ~ 1.4 % of it).
  PlantParams pp = friction_plant(0.0, 0.0);
  pp.friction.Fs = pp.friction.Fc;
  const Ramp r = slow_ramp(pp, 4e-5, 20e-3);
  const double w = 2.0 * pp.friction.Fc / m.A;  // 24390 Pa = 0.244 bar
  for (double x : {4e-3, 10e-3, 16e-3}) CHECK_CLOSE(r.width(x), w, 0.03, 0.0);
  // With the truck's Stribeck stiction the slow ramp sticks and slips: the loop lies between
  // the Coulomb and the static width.
  const Ramp s = slow_ramp(friction_plant(0.0, 0.0), 4e-5, 20e-3);
  for (double x : {4e-3, 10e-3, 16e-3}) {
    CHECK(s.width(x) > 0.97 * w);
    CHECK(s.width(x) < 1.05 * 2.0 * FrictionParams{}.Fs / m.A);
  }
}

TEST_CASE("viscous friction: -Fv v on top of the Coulomb and Stribeck force, always against the motion") {
  // plant/friction.hpp: Fc + (Fs - Fc) exp(-(v/vs)^2) against the direction, plus Fv v against
  // the velocity. The viscous part is what Fv adds to the same call with Fv = 0.
  FrictionParams on;
  on.Fv = 2000.0;
  FrictionParams off = on;
  off.Fv = 0.0;
  for (double v : {1e-4, 5e-3, 0.05, 0.3})
    for (double dir : {1.0, -1.0}) {
      const double vel = dir * v;
      const double viscous = sliding_friction(on, vel, dir) - sliding_friction(off, vel, dir);
      CHECK_CLOSE(viscous, -on.Fv * vel, 1e-9, 1e-12);
      CHECK(viscous * vel < 0.0);
      const double r = v / on.vs;
      CHECK_CLOSE(sliding_friction(off, vel, dir), -dir * (on.Fc + (on.Fs - on.Fc) * std::exp(-r * r)), 1e-12, 0.0);
    }
}

TEST_CASE("viscous friction in the plant: Fv is a damper beside model.D, and decelerates by Fv v / M") {
  // Without Coulomb and static friction (Fc = Fs = 0) the friction path with Fv is the model
  // with damping D + Fv: a release 1.5 kN off balance moves as the frictionless plant with
  // model.D doubled, to rounding (the friction path sums the same forces in another order).
  PlantParams visc = friction_plant(8e-3, 1500.0);
  visc.friction.Fc = visc.friction.Fs = 0.0;
  visc.friction.Fv = visc.model.D;
  PlantParams damped = friction_plant(8e-3, 1500.0);
  damped.friction.enabled = false;
  damped.model.D = 2.0 * visc.model.D;
  Plant a(visc), b(damped);
  double dx = 0.0, dv = 0.0, vmax = 0.0;
  for (int k = 0; k < 300; ++k) {
    a.step(kClosed);
    b.step(kClosed);
    dx = std::max(dx, std::fabs(a.state()(0) - b.state()(0)));
    dv = std::max(dv, std::fabs(a.state()(1) - b.state()(1)));
    vmax = std::max(vmax, std::fabs(b.state()(1)));
  }
  CHECK(vmax > 0.1);             // it did move (8 -> 14 mm, 0.28 m/s at most)
  CHECK(dx < 1e-12);             // 1 pm of the 6 mm travel (measured: ~2e-18 m)
  CHECK(dv < 1e-9 * vmax);
  // With the truck's Coulomb and Stribeck friction on: a piston sliding at v0 where the other
  // forces balance at rest decelerates by Fv v0 / M more with Fv on (the first-order change of
  // the velocity over a 1 us period; the spring's and the damping's second-order terms are
  // ~3e-4 of it).
  const double Fv = 2000.0, h = 1e-6;
  for (double v0 : {0.02, 0.1, -0.1}) {
    double dv_of[2], M = 0.0;
    for (int i = 0; i < 2; ++i) {
      PlantParams pp = friction_plant(8e-3, 0.0);
      pp.friction.Fv = i == 0 ? 0.0 : Fv;
      pp.x2_init = v0;
      pp.period = h;
      pp.substeps = 1;
      M = pp.model.M;
      Plant plant(pp);
      plant.step(kClosed);
      dv_of[i] = plant.state()(1) - v0;
    }
    CHECK_CLOSE(dv_of[1] - dv_of[0], -Fv * v0 / M * h, 1e-3, 0.0);
  }
}

TEST_CASE("dead stops with friction: inelastic, no penetration, held at rest") {
  PlantParams pp = valveset_plant(1, PlantPreset::Truck);
  Plant plant(pp);
  double lo = 1.0, hi = -1.0;
  bool at_stop_still = true;
  auto run = [&](ValveCommand c, int n) {
    for (int k = 0; k < n; ++k) {
      plant.step(c);
      const double x1 = plant.state()(0);
      lo = std::min(lo, x1);
      hi = std::max(hi, x1);
      if (x1 == 0.0 || x1 == pp.model.x1_max) at_stop_still = at_stop_still && plant.state()(1) == 0.0;
    }
  };
  run(kSupply, 500);
  CHECK(plant.state()(0) == pp.model.x1_max);
  CHECK(plant.state()(1) == 0.0);
  CHECK(plant.stuck());
  run(kExhaust, 2000);
  CHECK(plant.stuck());
  CHECK(plant.state()(1) == 0.0);
  // Vented to ambient, the load spring cannot beat Fs near the stop: friction holds the piston
  // where fl(x1) = A (p - P0) + Fs at most.
  CHECK(plant.state()(0) <= 0.2e-3);
  CHECK(lo >= 0.0);
  CHECK(hi <= pp.model.x1_max);
  CHECK(at_stop_still);
}

TEST_CASE("truck dead stops zero the velocity into them: a piston driven into either stop sticks there") {
  // The truck path (advance_truck) has its own stops. At a stop with no net force at rest there
  // and moving into it at 0.3 m/s: the impact takes the velocity, and at rest on the stop the
  // force test (|0| < Fs) holds it, so after one period it stands on the stop exactly, stuck.
  // Without the reset it would slide on at ~0.25 m/s (D and Fc take only ~20 % in 1 ms).
  for (int vs : {1, 2})
    for (bool upper : {false, true}) {
      PlantParams pp = valveset_plant(vs, PlantPreset::Truck);
      const ActuatorModel& m = pp.model;
      const double stop = upper ? m.x1_max : 0.0;
      pp.x1_init = stop;
      pp.p_init = pressure_for(m, stop, 0.0);
      pp.x2_init = upper ? 0.3 : -0.3;
      Plant plant(pp);
      CHECK(!plant.stuck());
      plant.step(kClosed);
      CHECK(plant.state()(0) == stop);
      CHECK(plant.state()(1) == 0.0);
      CHECK(plant.stuck());
    }
}

TEST_CASE("air bookkeeping with friction and tank: chamber and tank mass balances close") {
  for (int vs : {1, 2}) {
    PlantParams pp = valveset_plant(vs, PlantPreset::Truck);
    pp.supply_tank.p_init = 8.0e5;  // near cut-in: the compressor runs during the test
    Plant plant(pp);
    const double x3_0 = plant.state()(2), pt_0 = plant.supply_pressure();
    Rng rng(7);
    for (int k = 0; k < 6000; ++k) {
      const double u = rng.uniform();
      plant.step(u < 0.4 ? kSupply : u < 0.7 ? kClosed : kExhaust);
    }
    const ActuatorModel& m = pp.model;
    const double RT = m.R * m.T0;
    CHECK(plant.air_in() > 1e-3 && plant.air_out() > 1e-3 && plant.air_compressor() > 1e-3);
    CHECK_CLOSE(plant.air_in() - plant.air_out(), (plant.state()(2) - x3_0) / RT, 1e-10, 1e-15);
    CHECK_CLOSE(plant.air_compressor() - plant.air_in(),
                pp.supply_tank.V * (plant.supply_pressure() - pt_0) / RT, 1e-10, 1e-13);
  }
}

TEST_CASE("the tank droops with supply pulses and recovers through the compressor in its band") {
  PlantParams pp = valveset_plant(1, PlantPreset::Truck);
  pp.supply_tank.V = 0.005;  // a small tank, to reach cut-in in a few pulses
  const SupplyTankParams& t = pp.supply_tank;
  const double RT = pp.model.R * pp.model.T0;
  Plant plant(pp);
  CHECK(!plant.compressor_on());
  // Fill 40 ms, vent 60 ms, until the governor loads the compressor; then rest.
  bool droop_exact = true;
  int k = 0, pulses = 0;
  double lowest = plant.supply_pressure(), highest = lowest;
  for (; k < 20000 && !plant.compressor_on(); ++k) {
    const double pt = plant.supply_pressure(), in = plant.air_in();
    plant.step(k % 100 < 40 ? kSupply : kExhaust);
    pulses += k % 100 == 0;
    // The compressor off, the droop is exactly the air the supply valve let through.
    if (!plant.compressor_on())
      droop_exact = droop_exact && std::fabs(pt - plant.supply_pressure() - (plant.air_in() - in) * RT / t.V) < 1e-6;
  }
  CHECK(droop_exact);
  CHECK(plant.compressor_on());
  CHECK(pulses > 3);
  const int loaded_at = k;
  bool unloaded = false;
  for (; k < loaded_at + 20000; ++k) {
    plant.step(kClosed);
    lowest = std::min(lowest, plant.supply_pressure());
    highest = std::max(highest, plant.supply_pressure());
    unloaded = unloaded || !plant.compressor_on();
    if (unloaded) CHECK(!plant.compressor_on());  // stays off: nothing draws any more
  }
  CHECK(unloaded);
  // Within the governor band, give or take what a closing supply valve still lets through
  // (the dead time and closing delay) and one substep of compressor flow.
  const double h = pp.period / pp.substeps;
  const double late = pp.period + pp.dead_time + pp.supply_close_delay + h;
  CHECK(lowest >= t.cut_in - pp.umax_supply * RT / t.V * late);
  CHECK(lowest < t.cut_in);
  CHECK(highest >= t.cut_out && highest <= t.cut_out + t.w_compressor * RT / t.V * h);
  // Recovery at the compressor's rate R T0 w / V with the valves closed.
  PlantParams low = pp;
  low.supply_tank.p_init = t.cut_in - 1.0;
  Plant rec(low);
  CHECK(rec.compressor_on());
  for (int i = 0; i < 1000; ++i) rec.step(kClosed);
  CHECK_CLOSE(rec.supply_pressure() - low.supply_tank.p_init, t.w_compressor * RT / t.V * 1.0, 1e-9, 0.0);
}

TEST_CASE("truck valves: choked flow scaled by the stated factors; supply follows the tank") {
  const PlantParams real = valveset_plant(1, true), truck = valveset_plant(1, PlantPreset::Truck);
  CHECK_CLOSE(truck.umax_supply, kTruckSupplyCapacity * real.umax_supply, 1e-15, 0.0);
  CHECK_CLOSE(truck.umax_exhaust, kTruckExhaustCapacity * real.umax_exhaust, 1e-15, 0.0);
  Plant a(real), b(truck);
  const ActuatorModel& m = real.model;
  double ia, ib, oa, ob;
  a.flows(State(0, 0, m.P0 * m.V0), true, false, ia, oa);
  b.flows(State(0, 0, m.P0 * m.V0), true, false, ib, ob);  // tank at PS initially
  CHECK_CLOSE(ib, 0.88 * ia, 1e-12, 0.0);
  const double choked = ib;
  a.flows(State(0, 0, 4e5 * m.V0), false, true, ia, oa);
  b.flows(State(0, 0, 4e5 * m.V0), false, true, ib, ob);
  CHECK_CLOSE(ob, 1.10 * oa, 1e-12, 0.0);
  // Choked supply flow is proportional to the tank pressure.
  PlantParams low = truck;
  low.supply_tank.p_init = 0.8 * m.PS;
  Plant c(low);
  double ic, oc;
  c.flows(State(0, 0, m.P0 * m.V0), true, false, ic, oc);
  CHECK_CLOSE(ic, 0.8 * choked, 1e-12, 0.0);
}

TEST_CASE("truck sensors: 12-bit position over the stroke, 10 mbar pressure steps") {
  PlantParams pp = valveset_plant(2, PlantPreset::Truck);
  const double q = 25e-3 / 4096;
  CHECK(pp.x1_quant == q && pp.p_quant == 1000.0);
  CHECK(pp.x1_noise == 0.0 && pp.p_noise == 0.0);
  Plant plant(pp);
  bool on_grid = true;
  for (int k = 0; k < 300; ++k) {
    plant.step(k < 150 ? kSupply : kClosed);
    const Measurement y = plant.measure();
    on_grid = on_grid && std::fabs(std::remainder(y.x1, q)) < 1e-15 && std::fabs(std::remainder(y.p, 1000.0)) < 1e-9;
    on_grid = on_grid && std::fabs(y.x1 - plant.state()(0)) <= 0.5 * q + 1e-15 &&
              std::fabs(y.p - plant.pressure()) <= 500.0 + 1e-9;
  }
  CHECK(on_grid);
}

TEST_CASE("paper and realistic presets unchanged: options off, the same trajectory bit for bit") {
  for (int vs : {1, 2})
    for (bool realistic : {false, true}) {
      const PlantParams a = valveset_plant(vs, realistic);
      const PlantParams b = valveset_plant(vs, realistic ? PlantPreset::Realistic : PlantPreset::Paper);
      CHECK(!a.friction.enabled && !a.supply_tank.enabled);
      Plant pa(a), pb(b);
      Rng rng(3);
      bool same = true;
      for (int k = 0; k < 3000; ++k) {
        const double u = rng.uniform();
        const ValveCommand c = u < 0.4 ? kSupply : u < 0.7 ? kClosed : kExhaust;
        pa.step(c);
        pb.step(c);
        for (int i = 0; i < 3; ++i) same = same && same_bits(pa.state()(i), pb.state()(i));
        same = same && pa.supply_pressure() == a.model.PS && !pa.stuck();
      }
      CHECK(same);
      CHECK(!run_closed_loop(valveset_controller(vs), a, std::vector<double>(10, 5e-3).data(), 10).has_ps);
    }
  bool threw = false;
  try {
    valveset_plant(1, PlantPreset(7));
  } catch (const std::invalid_argument&) {
    threw = true;
  }
  CHECK(threw);
}

TEST_CASE("the closed loop logs the tank pressure as ps") {
  const std::vector<double> ref(2000, 16e-3);
  const RunLog L = run_closed_loop(valveset_controller(1), valveset_plant(1, PlantPreset::Truck), ref.data(), ref.size());
  CHECK(L.has_ps && L.ps.size() == ref.size());
  CHECK(L.ps.front() == 9.5e5);
  CHECK(L.ps.back() < L.ps.front());
  CHECK(std::is_sorted(L.ps.rbegin(), L.ps.rend()));  // compressor off above cut-in: only droops
}

TEST_CASE("validate() names the friction and tank fields") {
  auto msg = [](auto edit) {
    PlantParams pp = valveset_plant(1, PlantPreset::Truck);
    edit(pp);
    return pp.validate();
  };
  CHECK(msg([](PlantParams&) {}).empty());
  CHECK(msg([](PlantParams& p) { p.friction.Fs = 100.0; }).rfind("friction.Fs must be >= friction.Fc", 0) == 0);
  CHECK(msg([](PlantParams& p) { p.friction.Fc = -1.0; }).rfind("friction.Fc ", 0) == 0);
  CHECK(msg([](PlantParams& p) { p.friction.vs = 0.0; }).rfind("friction.vs ", 0) == 0);
  CHECK(msg([](PlantParams& p) { p.friction.v_stick = 1.0; }).rfind("friction.v_stick ", 0) == 0);
  CHECK(msg([](PlantParams& p) { p.supply_tank.V = 0.0; }).rfind("supply_tank.V ", 0) == 0);
  CHECK(msg([](PlantParams& p) { p.supply_tank.cut_out = 7e5; }).rfind("supply_tank.cut_out ", 0) == 0);
  CHECK(msg([](PlantParams& p) { p.supply_tank.p_init = 1e5; }).rfind("supply_tank.p_init ", 0) == 0);
  CHECK(msg([](PlantParams& p) { p.supply_tank.w_compressor = -1.0; }).rfind("supply_tank.w_compressor ", 0) == 0);
  // Off, the options are not checked.
  CHECK(msg([](PlantParams& p) { p.friction = FrictionParams{}; p.friction.Fs = -5.0; }).empty());
}

TEST_CASE("truck plant period and loop body allocate nothing") {
  for (int vs : {1, 2}) {
    Controller c(valveset_controller(vs));
    Plant plant(valveset_plant(vs, PlantPreset::Truck));
    const long before = alloc_counter::count();
    for (int k = 0; k < 20000; ++k) {
      Measurement y;
      const ControllerOutput o = loop_period(c, plant, (k / 500) % 2 ? 16e-3 : 5e-3, false, y);
      plant.step(o.cmd);
    }
    CHECK(alloc_counter::count() - before == 0);
  }
}

TEST_MAIN()

TEST_CASE("Karnopp band: a piston that slows into |v| < v_stick by the end of a step is at rest there") {
  // On balance at 8 mm (no net force: friction alone slows it), released upwards at v0. A v0
  // that stops inside the step stops at its zero crossing; a larger one is still moving at the
  // step's end, and the slowest such is in the band and sticks. So, bisecting v0 for the
  // smallest that still moves after one step: it leaves the step at v_stick or faster, never
  // creeping on inside the band towards a zero crossing in the next step.
  const PlantParams pp = friction_plant(8e-3, 0.0);
  const double vs = pp.friction.v_stick;
  auto after_step = [&](double v0) {
    Plant plant(pp);
    State x = plant.state();
    x(1) = v0;
    plant.set_state(x);
    plant.step(kClosed);
    return plant.state()(1);
  };
  double lo = 0.0, hi = 1.0;  // stops in the step / still moves after it [m/s]
  CHECK(after_step(lo) == 0.0);
  CHECK(after_step(hi) > 0.0);
  for (int i = 0; i < 80; ++i) {
    const double mid = 0.5 * (lo + hi);
    (after_step(mid) > 0.0 ? hi : lo) = mid;
  }
  const double slowest = after_step(hi);
  std::printf("  slowest still moving after a step: v0 %.9g m/s, then %.3g m/s (v_stick %.3g)\n", hi, slowest, vs);
  CHECK(slowest >= vs);
  CHECK(slowest < 1.01 * vs);  // and the band's edge decides it: just outside the band
  CHECK(after_step(lo) == 0.0);
}

TEST_CASE("Karnopp band: a piston slowing downwards inside it does not stick while the net force exceeds Fs") {
  // At 8 mm, the net force 5 mN below -Fs, released downwards at half v_stick: the seal's
  // damping (D |v| = 10 mN) slows it, so it is inside the band and decelerating, yet no static
  // friction can hold a force past Fs. It slides on (the band's force test at its position).
  const PlantParams pp = friction_plant(8e-3, -(FrictionParams{}.Fs + 5e-3));
  const double vs = pp.friction.v_stick;
  Plant plant(pp);
  State x = plant.state();
  x(1) = -0.5 * vs;
  plant.set_state(x);
  plant.step(kClosed);
  const double v = plant.state()(1);
  const double F = rest_force(pp.model, plant.state()(0), plant.pressure());
  std::printf("  after one step: v %.6g m/s (v_stick %.3g), the net force %.6f N (-Fs %.1f N)\n", v, vs, F,
              -pp.friction.Fs);
  CHECK(F < -pp.friction.Fs);  // still more than static friction holds
  CHECK(v > -vs);              // inside the band: it was slowing
  // Slowed only by the 5 mN it has to spare (and its 10 mN of damping) over the step's substeps:
  // most of its speed is left; stuck at a substep's end it would start again from rest.
  CHECK(v <= -0.4 * vs);
  CHECK(!plant.stuck());
}
