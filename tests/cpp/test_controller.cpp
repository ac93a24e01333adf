// The controller tick: refusals, dead band, law selection, valve rules, filter, determinism.
#include <cstring>
#include <vector>

#include "check.hpp"
#include "controller/controller.hpp"
#include "plant/rng.hpp"

using namespace clutchctl;

namespace {
const double kNaN = std::nan(""), kInf = HUGE_VAL;

ControllerInput input(double x1, double p, double ref) {
  ControllerInput in;
  in.x1 = x1;
  in.p = p;
  in.x1_ref = ref;
  return in;
}
}  // namespace

TEST_CASE("non-finite or implausible input is refused: both valves closed, reason given") {
  Controller c(valveset_controller(1));
  // Get a valve open first, so that the refusal has something to close.
  ControllerOutput o = c.step(input(0.0, 1.1e5, 16e-3));
  CHECK(o.cmd.supply);
  const struct { ControllerInput in; OffReason why; } cases[] = {
      {input(kNaN, 2e5, 5e-3), OffReason::BadPosition},
      {input(kInf, 2e5, 5e-3), OffReason::BadPosition},
      {input(0.05, 2e5, 5e-3), OffReason::BadPosition},
      {input(5e-3, kNaN, 5e-3), OffReason::BadPressure},
      {input(5e-3, -kInf, 5e-3), OffReason::BadPressure},
      {input(5e-3, 0.0, 5e-3), OffReason::BadPressure},
      {input(5e-3, 2e5, kNaN), OffReason::BadReference},
      {input(5e-3, 2e5, -1e-3), OffReason::BadReference},
      {input(5e-3, 2e5, 0.0251), OffReason::BadReference},
  };
  for (const auto& k : cases) {
    o = c.step(k.in);
    CHECK(!o.cmd.supply && !o.cmd.exhaust);
    CHECK(o.law == Law::Off);
    CHECK(o.reason == k.why);
    CHECK(std::isnan(o.V1) && std::isnan(o.s));  // nothing computed from it
  }
  ControllerInput v = input(5e-3, 2e5, 5e-3);
  v.has_x2 = true;
  v.x2 = kNaN;
  CHECK(c.step(v).reason == OffReason::BadVelocity);
  // The filter was not fed the bad samples: the next valid tick is finite and acts.
  o = c.step(input(1e-3, 1.1e5, 16e-3));
  CHECK(std::isfinite(o.x2_hat) && std::isfinite(o.V1) && std::isfinite(o.s));
  CHECK(o.reason == OffReason::None);
  CHECK(o.cmd.supply);
}

TEST_CASE("dead band 0.4 mm and the near-zero shut-down") {
  Controller c(valveset_controller(1, ControllerType::Global));
  CHECK(c.step(input(5.39e-3, 1.5e5, 5e-3)).reason == OffReason::DeadBand);
  CHECK(c.step(input(4.61e-3, 4e5, 5e-3)).reason == OffReason::DeadBand);
  const ControllerOutput o = c.step(input(5.41e-3, 4e5, 5e-3));
  CHECK(o.reason == OffReason::None && o.law == Law::Global && o.cmd.exhaust);
  Controller z(valveset_controller(1, ControllerType::Global));
  // On the stop below a 4 mm reference with too much air for it: the law says exhaust.
  const ControllerOutput nz = z.step(input(0.1e-3, 6e5, 4e-3));
  CHECK(nz.w_law == -1 && nz.reason == OffReason::NearZero && !nz.cmd.exhaust);
  CHECK(z.step(input(0.3e-3, 6e5, 4e-3)).cmd.exhaust);
  CHECK(z.step(input(0.1e-3, 1.1e5, 4e-3)).cmd.supply);  // supplying from the stop is allowed
}

TEST_CASE("dead band edge: off while |x1 - x1*| < 0.4 mm, acting at exactly 0.4 mm and beyond") {
  // Section IV: "the controller is shut down and w = 0 whenever |x~1| < 0.4 mm": strictly
  // inside. At 5 mm no pair of doubles is exactly 0.4 mm apart (0.4e-3 has bits below the ulp
  // of 5 mm), so the exact edge is taken at 0.4 / 0.8 mm, where x1 - x1* is exact (Sterbenz)
  // and equals dead_band. Above the target with 4 bar the law exhausts, below it with 1.1 bar
  // it supplies (x3* at 0.4-0.8 mm is ~1.7-2.2 bar); neither is near the rest stop's rule.
  const ControllerParams p = valveset_controller(1, ControllerType::Global);
  const double db = p.dead_band;
  CHECK(db == 0.4e-3);
  struct Edge { double x1, ref, p; };
  const Edge edges[] = {{2.0 * db, db, 4e5}, {db, 2.0 * db, 1.1e5}};
  for (const Edge& e : edges) {
    const double away = e.x1 > e.ref ? HUGE_VAL : -HUGE_VAL;  // from the target
    const struct { double x1; bool off; } at[] = {
        {std::nextafter(e.x1, -away), true},  // 1 ulp inside
        {e.x1 - (e.x1 > e.ref ? 1e-9 : -1e-9), true},  // 1 nm inside
        {e.x1, false},                         // exactly on the edge
        {std::nextafter(e.x1, away), false},   // 1 ulp outside
    };
    for (const auto& a : at) {
      Controller c(p);
      const ControllerOutput o = c.step(input(a.x1, e.p, e.ref));
      // The precondition: the controller's own |z1| sits where the case says.
      CHECK(a.off ? std::fabs(o.z1) < db : std::fabs(o.z1) >= db);
      CHECK(std::fabs(a.x1 - e.x1) > 0.0 || std::fabs(o.z1) == db);
      CHECK(o.w_law == (e.x1 > e.ref ? -1 : 1));
      if (a.off) {
        CHECK(o.law == Law::Off && o.reason == OffReason::DeadBand);
        CHECK(!o.cmd.supply && !o.cmd.exhaust);
      } else {
        CHECK(o.law == Law::Global && o.reason == OffReason::None);
        CHECK(o.cmd.w() == o.w_law);
      }
    }
  }
  // The benchmark's 5 mm target a hair (1 nm) either side of the edge.
  for (double sign : {1.0, -1.0})
    for (double hair : {-1e-9, 1e-9}) {
      Controller c(p);
      const ControllerOutput o = c.step(input(5e-3 + sign * (db + hair), sign > 0 ? 4e5 : 1.1e5, 5e-3));
      CHECK((o.reason == OffReason::DeadBand) == (hair < 0));
    }
}

TEST_CASE("controller III: local inside {V1 <= eps}, global outside") {
  ControllerParams p = valveset_controller(1);
  p.dead_band = 0.0;
  const ActuatorModel& m = p.model;
  const double x1s = 5e-3;
  for (double eps : {1e-9, 1e3}) {
    p.eps = eps;
    Controller c(p);
    const ControllerOutput o = c.step(input(x1s + 1e-4, m.x3_star(x1s) / m.V(x1s + 1e-4), x1s));
    CHECK(o.law == (o.V1 <= eps ? Law::Local : Law::Global));
    CHECK(o.law == (eps > 1 ? Law::Local : Law::Global));
    CHECK(o.w_law == (o.law == Law::Local ? -int(sgn(o.z3)) : -int(sgn(o.s))));
  }
}

TEST_CASE("never both valves open, on any input stream") {
  for (int vs : {1, 2}) {
    Controller c(valveset_controller(vs));
    Rng rng(3);
    for (int k = 0; k < 100000; ++k) {
      const ControllerOutput o =
          c.step(input(25e-3 * rng.uniform(), 1e5 + 8e5 * rng.uniform(), 25e-3 * rng.uniform()));
      CHECK(!(o.cmd.supply && o.cmd.exhaust));
    }
  }
}

TEST_CASE("valveset II: a valve opens at most once per 20 ms (per valve, or shared)") {
  for (bool shared : {false, true}) {
    ControllerParams p = valveset_controller(2);
    p.timing.shared_interval = shared;
    Controller c(p);
    Rng rng(5);
    long last[2] = {-1000, -1000}, last_any = -1000, min_gap = 1000000, min_gap_any = 1000000;
    bool prev[2] = {false, false};
    int openings = 0;
    for (long k = 0; k < 50000; ++k) {
      const ControllerOutput o =
          c.step(input(25e-3 * rng.uniform(), 1e5 + 8e5 * rng.uniform(), 25e-3 * rng.uniform()));
      const bool now[2] = {o.cmd.supply, o.cmd.exhaust};
      for (int i = 0; i < 2; ++i) {
        if (now[i] && !prev[i]) {
          min_gap = std::min(min_gap, k - last[i]);
          min_gap_any = std::min(min_gap_any, k - last_any);
          last[i] = last_any = k;
          ++openings;
        }
        prev[i] = now[i];
      }
    }
    CHECK(openings > 1000);
    CHECK(min_gap == 20);  // the limit is reached, and never beaten
    if (shared) CHECK(min_gap_any == 20);
    else CHECK(min_gap_any < 20);
  }
}

TEST_CASE("valve timing: minimum on, off and changeover times") {
  ValveTimingParams tp;
  tp.min_on = 3e-3;
  tp.min_off = 2e-3;
  tp.changeover = 2e-3;
  ValveTiming t(tp, 1e-3);
  t.reset();
  const ValveCommand S{true, false}, E{false, true}, C{};
  CHECK(t.apply(S) == S);
  CHECK(t.apply(C) == S);  // on for 1 period only: stays on
  CHECK(t.apply(E) == S);  // on for 2
  CHECK(t.apply(E) == C);  // on for 3: may close; exhaust waits for the changeover
  CHECK(t.apply(E) == C);
  CHECK(t.apply(E) == E);
  CHECK(t.force_closed() == C);  // fail-safe ignores the minimum on time
  CHECK(t.apply(E) == C);        // off for 1 < min_off
  CHECK(t.apply(E) == E);
  ValveTiming u(ValveTimingParams{}, 1e-3);
  u.reset();
  CHECK(u.apply(S) == S);
  CHECK(u.apply(E) == E);  // without limits, supply -> exhaust in one period
  CHECK(u.apply(ValveCommand{true, true}) == C);
}

TEST_CASE("reset keeps the valve timing history: no early reopening (valveset II: 20 ms)") {
  const ControllerParams cp = valveset_controller(2);
  Controller c(cp);
  const ControllerInput want_supply{0.0, cp.model.P0, 8e-3};
  ControllerInput refused = want_supply;
  refused.x1_ref = std::nan("");
  CHECK(c.step(want_supply).cmd.supply);  // k = 0: the supply opens
  CHECK(!c.step(refused).cmd.supply);     // k = 1, 2: closed
  CHECK(!c.step(refused).cmd.supply);
  c.reset();  // k = 3: 3 ms after the opening
  int first_open = -1;
  for (int k = 3; k < 40 && first_open < 0; ++k)
    if (c.step(want_supply).cmd.supply) first_open = k;
  CHECK(first_open == 20);
}

TEST_CASE("velocity filter 40^2 s/(s+40)^2: zero for a constant, the slope for a ramp") {
  VelocityFilter f(40.0, 1e-3);
  for (int k = 0; k < 100; ++k) CHECK(f.update(7e-3) == 0.0);
  VelocityFilter r(40.0, 1e-3);
  double y = 0;
  for (int k = 0; k < 1000; ++k) y = r.update(0.05 * k * 1e-3);
  CHECK_CLOSE(y, 0.05, 1e-6, 0.0);
  // A unit step between samples 0 and 1. Tustin treats the input as linear between samples, so
  // the reference is the continuous response to that 1 ms ramp: the mean of the step response
  // g(t) = a^2 t e^{-a t} over [t - T, t], with int g = -(a t + 1) e^{-a t}. Compared on the
  // rising and falling flanks (5 ms, 60 ms), where a one-sample shift would show.
  VelocityFilter st(40.0, 1e-3);
  st.update(0.0);
  const auto G = [](double t) { return -(40.0 * t + 1.0) * std::exp(-40.0 * t); };
  for (int k = 1; k <= 60; ++k) {
    y = st.update(1.0);
    const double t = k * 1e-3;
    if (k == 5 || k == 60) CHECK_CLOSE(y, (G(t) - G(t - 1e-3)) / 1e-3, 1e-3, 0.0);
  }
}

TEST_CASE("the filter restarts at rest after a gap of refused samples") {
  Controller c(valveset_controller(1));
  for (int k = 0; k < 10; ++k) c.step(input(5e-3, 3e5, 5e-3));
  for (int k = 0; k < 50; ++k) c.step(input(kNaN, 3e5, 5e-3));  // sensor lost while moving
  const ControllerOutput o = c.step(input(7.5e-3, 3e5, 5e-3));  // 2.5 mm further on
  CHECK(o.x2_hat == 0.0);  // not 2.5 mm in one period (2.5 m/s through the filter)
  Controller d(valveset_controller(1));
  for (int k = 0; k < 10; ++k) d.step(input(5e-3, 3e5, 5e-3));
  d.step(input(kNaN, 3e5, 5e-3));  // one refused sample is bridged
  CHECK(d.step(input(5.1e-3, 3e5, 5e-3)).x2_hat > 0.0);
}

TEST_CASE("deterministic: the same input stream gives bit-identical outputs") {
  auto run = [](std::vector<double>& out) {
    Controller c(valveset_controller(2));
    Rng rng(11);
    for (int k = 0; k < 20000; ++k) {
      const ControllerOutput o =
          c.step(input(25e-3 * rng.uniform(), 1e5 + 8e5 * rng.uniform(), 25e-3 * rng.uniform()));
      out.insert(out.end(), {o.V1, o.V2, o.s, o.z3, o.x2_hat, double(o.cmd.w())});
    }
  };
  std::vector<double> a, b;
  run(a);
  run(b);
  CHECK(a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

TEST_CASE("the tick's cached reference terms give the laws' values bit for bit") {
  // Controller::step keeps V(x1*), x3*(x1*) and Fl(x1*) while x1* stays and takes one exp(-Ll x1)
  // and one log per tick; its outputs must be those of the laws computed afresh, and of the
  // textbook forms of s (eq 17) and V2 (eq 14), bit for bit: also when the reference returns to an
  // earlier value, and at x1* = +0 and -0.
  const auto same = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  const double refs[] = {5e-3, 12e-3, 0.0, -0.0, 5e-3, 16e-3, 16e-3, 1e-3};
  int compared = 0;
  for (int vs : {1, 2}) {
    for (ControllerType t : {ControllerType::Local, ControllerType::Global, ControllerType::Combined}) {
      const ControllerParams cp = valveset_controller(vs, t);
      const ActuatorModel& m = cp.model;
      const Gains& g = cp.gains;
      Controller c(cp);
      Rng rng(3);
      for (int k = 0; k < 4000; ++k) {
        const double x1s = refs[(k / 250) % 8];
        const double x1 = 20e-3 * rng.uniform(), p = 1.1e5 + 5e5 * rng.uniform();
        const ControllerOutput o = c.step(input(x1, p, x1s));
        const double x3 = p * m.V(x1);
        const BacksteppingZ z = backstepping_z(m, g, x1, o.x2_hat, x3, x1s);
        const double x3e = x3 - m.x3_star(x1s);
        const double s_text = g.lambda2 * x3e - g.alpha2 / m.M * std::log(m.V(x1) / m.V(x1s));
        const double V2_text =
            g.alpha2 * ((m.Fl(x1) - m.Fl(x1s) - x3 * std::log(m.V(x1) / m.V(x1s)) + m.A * m.P0 * (x1 - x1s)) / m.M) +
            0.5 * g.alpha2 * o.x2_hat * o.x2_hat + 0.5 * g.lambda2 * x3e * x3e;
        const bool ok = same(o.x3, x3) && same(o.x3_err, x3e) && same(o.z1, z.z1) && same(o.z2, z.z2) &&
                        same(o.z3, z.z3) && same(o.V1, V1(g, z)) && same(o.s, s_of(m, g, x1, x3, x1s)) &&
                        same(o.V2, V2(m, g, x1, o.x2_hat, x3, x1s)) && same(o.s, s_text) && same(o.V2, V2_text);
        if (!ok) {
          CHECK(ok);
          return;
        }
        ++compared;
      }
    }
  }
  CHECK(compared == 6 * 4000);
}

TEST_CASE("invalid controller parameters are rejected with the field's name") {
  auto msg = [](auto edit) {
    ControllerParams p;
    edit(p);
    return p.validate();
  };
  CHECK(msg([](ControllerParams&) {}).empty());
  CHECK(msg([](ControllerParams& p) { p.gains.k = -1; }).rfind("gains.k ", 0) == 0);
  CHECK(msg([](ControllerParams& p) { p.eps = kNaN; }).rfind("eps ", 0) == 0);
  CHECK(msg([](ControllerParams& p) { p.model.V0 = 0; }).rfind("model.V0 ", 0) == 0);
  CHECK(msg([](ControllerParams& p) { p.x1_meas_min = 1; }).rfind("x1_meas_min", 0) == 0);
  CHECK(msg([](ControllerParams& p) { p.x1_meas_min = p.x1_meas_max; }) ==
        "x1_meas_min must be below x1_meas_max (both finite)");  // an empty range accepts no reading
  CHECK(msg([](ControllerParams& p) { p.timing.min_on = -1; }).rfind("timing.min_on", 0) == 0);
  CHECK(msg([](ControllerParams& p) { p.type = ControllerType(9); }).rfind("type", 0) == 0);
  CHECK(msg([](ControllerParams& p) { p.x1_meas_min = -0.02; }).rfind("x1_meas_min ", 0) == 0);
  CHECK(msg([](ControllerParams& p) { p.period = 1e-20; }).rfind("period ", 0) == 0);
  bool threw = false;
  try {
    valveset_controller(3);
  } catch (const std::invalid_argument&) {
    threw = true;
  }
  CHECK(threw);
}

TEST_MAIN()

TEST_CASE("controller names: one table, read exactly by parse_controller_type") {
  // clutchd's config and the C API parse through this; Python reads the same table.
  for (const ControllerTypeName& n : kControllerTypeNames) {
    ControllerType a{}, b{};
    CHECK(parse_controller_type(n.paper, a));
    CHECK(parse_controller_type(n.word, b));
    CHECK(a == n.type);
    CHECK(b == n.type);
  }
  ControllerType t = ControllerType::Combined;
  CHECK(!parse_controller_type("iii", t));  // exact spellings only in C++
  CHECK(!parse_controller_type("V", t));
  CHECK(!parse_controller_type("", t));
  CHECK(t == ControllerType::Combined);
  CHECK(controller_type_choices() ==
        "\"I\", \"II\", \"III\", \"IV\", \"PID\" or \"SMC\" (or \"local\", \"global\", \"combined\", \"robust\", "
        "\"pid\", \"smc\")");
}

TEST_CASE("each valveset's gains: the paper's (docs/EQUATIONS.md) and the baselines' tuning (docs/BASELINES.md)") {
  // A valveset given the other's gains still runs and still obeys every rule: only these numbers
  // (and the Python goldens) tell. The paper's Appendix A for I-III, Section IV's 20 ms rule.
  for (ControllerType t : {ControllerType::Local, ControllerType::Global, ControllerType::Combined}) {
    const ControllerParams a = valveset_controller(1, t), b = valveset_controller(2, t);
    CHECK(a.gains.k == 382.0 && a.gains.b == 10.0 && a.gains.alpha1 == 400.0 && a.gains.beta1 == 0.003);
    CHECK(a.gains.lambda1 == 0.1 && a.gains.alpha2 == 3.839 && a.gains.lambda2 == 1.0 && a.eps == 9.7e-7);
    CHECK(a.timing.min_open_interval == 0.0);
    CHECK(b.gains.k == 10.0 && b.gains.b == 10.0 && b.gains.alpha1 == 400.0 && b.gains.beta1 == 4.0);
    CHECK(b.gains.lambda1 == 1e-5 && b.gains.alpha2 == 2.726 && b.gains.lambda2 == 1.0 && b.eps == 4.5e-7);
    CHECK(b.timing.min_open_interval == 20e-3);
  }
  // The baselines' chosen gains ("chosen" lines of docs/BASELINES.md).
  const PidParams p1 = valveset_controller(1, ControllerType::Pid).pid, p2 = valveset_controller(2, ControllerType::Pid).pid;
  CHECK(p1.frame == 20 && p1.kp == 2e7 && p1.ki == 0.0 && p1.kd == 0.0 && p1.duty_gain == 1.5e-5 && p1.p_dead == 8000.0);
  CHECK(p2.frame == 20 && p2.kp == 4e7 && p2.ki == 0.0 && p2.kd == 0.0 && p2.duty_gain == 0.75e-5 && p2.p_dead == 8000.0);
  const SmcParams s1 = valveset_controller(1, ControllerType::Smc).smc, s2 = valveset_controller(2, ControllerType::Smc).smc;
  CHECK(s1.lam == 1000.0 && s1.kpress == 4e-5 && s1.phi == 0.4 && s1.phi_off == 0.4);
  CHECK(s2.lam == 500.0 && s2.kpress == 2e-5 && s2.phi == 0.4 && s2.phi_off == 0.4);
}

TEST_CASE("IV and the baselines report x3 = p V(x1) (eq 21) and z1 = x1 - x1*, as I-III do") {
  // Their laws do not use these outputs (the cached-terms case checks I-III's): the log, the
  // FMU and the XCP tables do, and a wrong x3 there reads as a wrong air mass.
  Rng r(11);
  for (ControllerType t : {ControllerType::Robust, ControllerType::Pid, ControllerType::Smc})
    for (int vs : {1, 2}) {
      const ControllerParams cp = valveset_controller(vs, t);
      Controller c(cp);
      int bad = 0;
      for (int k = 0; k < 400; ++k) {
        const double x1 = 1e-3 + 15e-3 * r.uniform(), p = 1.2e5 + 5e5 * r.uniform();
        const double ref = k < 200 ? 6e-3 : 3e-3 + 10e-3 * r.uniform();
        const ControllerOutput o = c.step(input(x1, p, ref));
        if (!(o.x3 == p * cp.model.V(x1)) || !(o.z1 == x1 - ref)) ++bad;
        // The baselines' air error is against eq (2)'s x3* (IV's against its own target).
        if (t != ControllerType::Robust && !(o.x3_err == o.x3 - cp.model.x3_star(ref))) ++bad;
      }
      CHECK(bad == 0);
    }
}

TEST_CASE("IV's reported x3_err is against the target its core approaches: from below only while x1* is above x1") {
  // IV's air target depends on the direction of approach (eq IV.1: + d Fc, the friction the
  // piston must overcome). Its core plans a move towards x1* from below (d = +1) only when x1*
  // is above x1, and from above otherwise, at x1 = x1* too (RobustCore::want); the reported
  // x3_err = x3 - target uses the same direction. Checked on a fresh controller against a fresh
  // core of the same parameters (nothing learnt yet: the prior's targets), its friction started
  // at a calibration's 150 N (the default 0 makes the two directions' targets equal).
  for (int vs : {1, 2}) {
    ControllerParams cp = valveset_controller(vs, ControllerType::Robust);
    cp.robust.friction_init = 150.0;
    const RobustCore core(cp.model, cp.robust, cp.period, cp.near_zero);
    const double ref = 8e-3, p = 2.5e5;
    const double up = core.x3_target(ref, 1), down = core.x3_target(ref, -1);
    // 2 Fc V(x1*) / A apart (eq IV.1).
    CHECK_CLOSE(up - down, 2.0 * 150.0 * cp.model.V(ref) / cp.model.A, 1e-9, 0.0);
    for (double x1 : {ref - 1e-3, ref, ref + 1e-3}) {
      Controller c(cp);
      const ControllerOutput o = c.step(input(x1, p, ref));
      CHECK(o.x3 == p * cp.model.V(x1));
      CHECK(o.x3_err == o.x3 - (x1 < ref ? up : down));
    }
  }
}

TEST_CASE("the velocity filter bridges up to kMaxMissed refused positions and restarts at rest after more") {
  // A piston rising at 20 mm/s; k refused (NaN) positions; then the ramp's position again. Up to
  // kMaxMissed (2) the filter keeps its state (its estimate goes on, the gap's motion included);
  // after more it restarts at rest from that position: an estimate of exactly 0.
  for (int gap = 0; gap <= 5; ++gap) {
    Controller c(valveset_controller(1));
    const double v = 20e-3, dt = 1e-3;
    int k = 0;
    for (; k < 300; ++k) c.step(input(1e-3 + v * dt * k, 3e5, 10e-3));
    for (int j = 0; j < gap; ++j, ++k) CHECK(c.step(input(std::nan(""), 3e5, 10e-3)).reason == OffReason::BadPosition);
    const ControllerOutput o = c.step(input(1e-3 + v * dt * k, 3e5, 10e-3));
    std::printf("  %d refused: x2_hat %.4f m/s\n", gap, o.x2_hat);
    if (gap <= 2)
      CHECK(o.x2_hat > 0.5 * v);
    else
      CHECK(o.x2_hat == 0.0);
  }
}
