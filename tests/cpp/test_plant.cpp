// Physics of the simulated actuator: equilibrium, open-loop energy, dead stops, air mass
// balance, valve delays, orifice flow, measurements, validation.
#include <algorithm>

#include "check.hpp"
#include "plant/plant.hpp"

using namespace clutchctl;

namespace {
constexpr ValveCommand kClosed{false, false}, kSupply{true, false}, kExhaust{false, true};

PlantParams at_rest(double x1, double p) {
  PlantParams pp;
  pp.x1_init = x1;
  pp.p_init = p;
  return pp;
}

// VC of eq (72): kinetic plus potential energy about (x1*, x3*) with x3 = x3* held.
double VC(const ActuatorModel& m, double x1, double x2, double x1s) {
  const double x3s = m.x3_star(x1s);
  const double integral =
      (m.Fl(x1) - m.Fl(x1s) - x3s * std::log(m.V(x1) / m.V(x1s)) + m.A * m.P0 * (x1 - x1s)) / m.M;
  return 0.5 * x2 * x2 + integral;
}
}  // namespace

TEST_CASE("the equilibrium x3* holds still with the valves closed") {
  for (int vs : {1, 2})
    for (double x1s : {2e-3, 5e-3, 16e-3}) {
      const ActuatorModel m = valveset_model(vs);
      PlantParams pp = valveset_plant(vs);
      pp.x1_init = x1s;
      pp.p_init = m.x3_star(x1s) / m.V(x1s);
      Plant plant(pp);
      for (int k = 0; k < 1000; ++k) plant.step(kClosed);
      CHECK_CLOSE(plant.state()(0), x1s, 0.0, 1e-12);
      CHECK_CLOSE(plant.state()(1), 0.0, 0.0, 1e-12);
    }
}

TEST_CASE("open-loop energy VC (eq 72) never increases, and decays") {
  const ActuatorModel m;
  for (double x1_0 : {0.5e-3, 10e-3, 24e-3}) {
    const double x1s = 5e-3;
    PlantParams pp;
    pp.x1_init = x1_0;
    pp.p_init = m.x3_star(x1s) / m.V(x1_0);  // x3 = x3*: same air, different position
    Plant plant(pp);
    double prev = VC(m, x1_0, 0.0, x1s);
    const double first = prev;
    bool monotone = true;
    for (int k = 0; k < 2000; ++k) {
      plant.step(kClosed);
      const double v = VC(m, plant.state()(0), plant.state()(1), x1s);
      monotone = monotone && v <= prev + 1e-12 * std::fabs(first);
      prev = v;
    }
    CHECK(monotone);
    CHECK(prev < 1e-6 * first);
    CHECK_CLOSE(plant.state()(0), x1s, 0.0, 1e-9);
  }
}

TEST_CASE("dead stops at 0 and 25 mm: no penetration, x3 stays positive") {
  for (int flow : {0, 1}) {
    PlantParams pp;
    pp.flow = FlowModel(flow);
    Plant plant(pp);
    double lo = 1.0, hi = -1.0, x3min = 1e9;
    auto run = [&](ValveCommand c, int n) {
      for (int k = 0; k < n; ++k) {
        plant.step(c);
        lo = std::min(lo, plant.state()(0));
        hi = std::max(hi, plant.state()(0));
        x3min = std::min(x3min, plant.state()(2));
      }
    };
    run(kSupply, 500);
    CHECK(plant.state()(0) == 0.025);
    CHECK(plant.state()(1) == 0.0);
    run(kExhaust, 1500);
    CHECK(plant.state()(0) == 0.0);
    CHECK(plant.state()(1) == 0.0);
    CHECK(lo >= 0.0);
    CHECK(hi <= 0.025);
    CHECK(x3min > 0.0);
    // Vents to ambient, not below: at most one RK4 substep of flow past P0.
    const double h = pp.period / pp.substeps;
    CHECK(plant.pressure() >= pp.model.P0 - pp.umax_exhaust * pp.model.R * pp.model.T0 * h / pp.model.V0);
  }
}

TEST_CASE("dead stops zero the velocity into them: a piston driven into either stop rests there") {
  // At the stop with the net force at rest there zero (lower: p = P0, fl(0) = 0; upper: the
  // pressure that carries fl(x1_max)) and moving into it at 0.3 m/s. The impact is inelastic:
  // the velocity into the stop is gone at the first substep, and with no force left nothing
  // moves it afterwards, so after the period the piston rests on the stop (only rounding of the
  // zero force remains: ~1e-17 m/s, ~1e-20 m). Without the reset it would still move at
  // ~exp(-D T / M) v0 = 0.25 m/s.
  // Once in a quiet period (rk4_substeps) and once with a valve switching inside the period
  // (rk4_one): at the lower stop an exhaust at ambient moves no air, at the upper one a supply
  // presses the piston into the stop.
  const ActuatorModel m;
  const double v0 = 0.3;
  for (bool event : {false, true})
    for (bool upper : {false, true}) {
      const double stop = upper ? m.x1_max : 0.0;
      PlantParams pp = at_rest(stop, m.P0 + m.fl(stop) / m.A);
      pp.x2_init = upper ? v0 : -v0;
      if (event) pp.supply_open_delay = pp.exhaust_open_delay = 0.5e-3;
      Plant plant(pp);
      plant.step(!event ? kClosed : upper ? kSupply : kExhaust);
      CHECK_CLOSE(plant.state()(0), stop, 0.0, 1e-12);
      CHECK_CLOSE(plant.state()(1), 0.0, 0.0, 1e-9);
    }
  // Moving away from a stop is no impact: the velocity is kept (less the damping's share).
  for (bool upper : {false, true}) {
    const double stop = upper ? m.x1_max : 0.0;
    PlantParams pp = at_rest(stop, m.P0 + m.fl(stop) / m.A);
    pp.x2_init = upper ? -v0 : v0;
    Plant plant(pp);
    plant.step(kClosed);
    CHECK(std::fabs(plant.state()(1)) > 0.5 * v0);
    CHECK(plant.state()(1) * pp.x2_init > 0.0);
  }
}

TEST_CASE("air mass balance: air in - air out = change of pV / (R T0)") {
  for (int flow : {0, 1}) {
    PlantParams pp = valveset_plant(2, flow == 1);
    Plant plant(pp);
    const double x3_0 = plant.state()(2);
    Rng rng(7);
    for (int k = 0; k < 3000; ++k) {
      const double u = rng.uniform();
      plant.step(u < 0.4 ? kSupply : u < 0.7 ? kClosed : kExhaust);
    }
    const ActuatorModel& m = pp.model;
    CHECK(plant.air_in() > 1e-3);
    CHECK(plant.air_out() > 1e-3);
    CHECK_CLOSE(plant.air_in() - plant.air_out(), (plant.state()(2) - x3_0) / (m.R * m.T0), 1e-10, 1e-15);
  }
}

TEST_CASE("ideal valves: flow follows the command at constant Umax") {
  PlantParams pp = at_rest(0.0, 2e5);
  Plant plant(pp);
  plant.step(kSupply);
  CHECK_CLOSE(plant.air_in(), pp.umax_supply * 1e-3, 1e-12, 0.0);
  plant.step(kExhaust);
  CHECK_CLOSE(plant.air_out(), pp.umax_exhaust * 1e-3, 1e-12, 0.0);
}

TEST_CASE("valve delays: dead time plus opening time, exact for any substep") {
  for (int sub : {1, 3, 8}) {
    PlantParams pp;
    pp.substeps = sub;
    pp.dead_time = 0.17e-3;
    pp.supply_open_delay = 0.5e-3;
    pp.supply_close_delay = 2.5e-3;
    Plant plant(pp);
    plant.step(kSupply);  // opens at 0.67 ms: flows for 0.33 ms of this period
    CHECK_CLOSE(plant.air_in(), pp.umax_supply * 0.33e-3, 1e-9, 0.0);
    plant.step(kClosed);  // closes at 1 + 2.67 ms
    for (int k = 0; k < 5; ++k) plant.step(kClosed);
    CHECK_CLOSE(plant.air_in(), pp.umax_supply * (3.67e-3 - 0.67e-3), 1e-9, 0.0);
    CHECK(!plant.supply_open());
  }
}

TEST_CASE("exhaust delays too: exact for any substep, with nothing pending on the supply valve") {
  // The period's fast path integrates without the event logic when no event falls inside it;
  // an exhaust event inside a period must keep the slow path even with the supply idle.
  for (int sub : {1, 3, 8}) {
    PlantParams pp = at_rest(5e-3, 9e5);
    pp.substeps = sub;
    pp.dead_time = 0.17e-3;
    pp.exhaust_open_delay = 0.5e-3;
    pp.exhaust_close_delay = 2.5e-3;
    Plant plant(pp);
    plant.step(kExhaust);  // opens at 0.67 ms
    CHECK_CLOSE(plant.air_out(), pp.umax_exhaust * 0.33e-3, 1e-9, 0.0);
    plant.step(kClosed);  // closes at 1 + 2.67 ms
    for (int k = 0; k < 5; ++k) plant.step(kClosed);
    CHECK_CLOSE(plant.air_out(), pp.umax_exhaust * (3.67e-3 - 0.67e-3), 1e-9, 0.0);
    CHECK(!plant.exhaust_open() && plant.air_in() == 0.0);
  }
}

TEST_CASE("a pulse shorter than the opening time never opens the valve") {
  PlantParams pp;
  pp.supply_open_delay = 3e-3;
  pp.supply_close_delay = 0.5e-3;
  Plant plant(pp);
  plant.step(kSupply);
  for (int k = 0; k < 10; ++k) plant.step(kClosed);
  CHECK(plant.air_in() == 0.0);
}

TEST_CASE("orifice flow: choked at Umax from supply, vanishing at equal pressures") {
  PlantParams pp = valveset_plant(1, true);
  Plant plant(pp);
  const ActuatorModel& m = pp.model;
  double in = 0, out = 0;
  plant.flows(State(0, 0, m.P0 * m.V0), true, false, in, out);
  CHECK_CLOSE(in, pp.umax_supply, 1e-12, 0.0);  // 1.095 / 9.5 is far below the critical ratio
  plant.flows(State(0, 0, 4e5 * m.V0), false, true, in, out);
  CHECK_CLOSE(out, pp.umax_exhaust * 4e5 / m.PS, 1e-12, 0.0);  // choked: proportional to p
  plant.flows(State(0, 0, 1.001 * m.P0 * m.V0), false, true, in, out);
  CHECK(out > 0.0 && out < 0.1 * pp.umax_exhaust * 1.001 * m.P0 / m.PS);  // subsonic
  plant.flows(State(0, 0, 0.999 * m.PS * m.V0), true, false, in, out);
  CHECK(in > 0.0 && in < 0.1 * pp.umax_supply);
  // Continuous at the critical ratio.
  const double pc = m.PS * 0.528281787717174;
  double a = 0, b = 0;
  plant.flows(State(0, 0, pc * (1 - 1e-9) * m.V0), true, false, a, out);
  plant.flows(State(0, 0, pc * (1 + 1e-9) * m.V0), true, false, b, out);
  CHECK_CLOSE(a, b, 1e-6, 0.0);
}

TEST_CASE("measurements: the same seed gives the same noise; quantisation") {
  PlantParams pp = at_rest(5e-3, 3e5);
  pp.x1_noise = 10e-6;
  pp.p_noise = 500.0;
  pp.x1_quant = 5e-6;
  pp.p_quant = 100.0;
  pp.seed = 42;
  Plant a(pp), b(pp);
  pp.seed = 43;
  Plant c(pp);
  int differ = 0;
  double sum = 0, sum2 = 0;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    const Measurement ya = a.measure(), yb = b.measure(), yc = c.measure();
    CHECK(ya.x1 == yb.x1 && ya.p == yb.p);
    differ += ya.x1 != yc.x1;
    CHECK_CLOSE(std::remainder(ya.x1, 5e-6), 0.0, 0.0, 1e-12);
    CHECK_CLOSE(std::remainder(ya.p, 100.0), 0.0, 0.0, 1e-6);
    sum += ya.x1 - 5e-3;
    sum2 += (ya.x1 - 5e-3) * (ya.x1 - 5e-3);
  }
  CHECK(differ > n / 2);
  CHECK_CLOSE(sum / n, 0.0, 0.0, 0.3e-6);
  CHECK_CLOSE(std::sqrt(sum2 / n), std::sqrt(10e-6 * 10e-6 + 5e-6 * 5e-6 / 12), 0.03, 0.0);
}

TEST_CASE("validate() names the bad field") {
  auto msg = [](auto edit) {
    PlantParams pp;
    edit(pp);
    return pp.validate();
  };
  CHECK(msg([](PlantParams&) {}).empty());
  CHECK(msg([](PlantParams& p) { p.model.M = -1; }).rfind("model.M ", 0) == 0);
  CHECK(msg([](PlantParams& p) { p.model.A = 0; }).rfind("model.A ", 0) == 0);
  CHECK(msg([](PlantParams& p) { p.model.Kl = std::nan(""); }).rfind("model.Kl ", 0) == 0);
  CHECK(msg([](PlantParams& p) { p.model.PS = 0.5e5; }).rfind("model.PS ", 0) == 0);
  CHECK(msg([](PlantParams& p) { p.substeps = 0; }).rfind("substeps ", 0) == 0);
  CHECK(msg([](PlantParams& p) { p.dead_time = 1.0; }).rfind("dead_time ", 0) == 0);
  CHECK(msg([](PlantParams& p) { p.x1_init = 0.03; }).rfind("x1_init ", 0) == 0);
  bool threw = false;
  try {
    PlantParams pp;
    pp.umax_supply = -1;
    Plant plant(pp);
  } catch (const std::invalid_argument& e) {
    threw = std::string(e.what()).rfind("umax_supply", 0) == 0;
  }
  CHECK(threw);
}

TEST_MAIN()

TEST_CASE("reset() starts the air counters afresh: a run after it counts as a fresh plant does") {
  // The run summary's air totals are per run: a plant reset for the next run counts from zero.
  for (int flow : {0, 1}) {
    const PlantParams pp = valveset_plant(2, flow == 1);
    Plant used(pp), fresh(pp);
    for (int k = 0; k < 300; ++k) used.step(k < 100 ? kSupply : k < 200 ? kClosed : kExhaust);
    CHECK(used.air_in() > 0.0 && used.air_out() > 0.0);
    used.reset();
    CHECK(used.air_in() == 0.0 && used.air_out() == 0.0 && used.air_compressor() == 0.0);
    for (int k = 0; k < 50; ++k) {
      used.step(kSupply);
      fresh.step(kSupply);
    }
    CHECK(used.air_in() == fresh.air_in() && used.air_in() > 0.0);
  }
}
