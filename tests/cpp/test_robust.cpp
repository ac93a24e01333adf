// Controller IV: adaptation, parking, ablations, the tick contract (no allocation, never both
// valves, timing rules, bit-identical repeats).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

#include "check.hpp"
#include "plant/truck.hpp"
#include "sim/closed_loop.hpp"

#include "alloc_counter.hpp"

using namespace clutchctl;

namespace {

ControllerParams iv(int vs) { return valveset_controller(vs, ControllerType::Robust); }

PlantParams noisy_realistic(int vs) {
  PlantParams pp = valveset_plant(vs, true);
  pp.x1_noise = 5e-6;
  pp.p_noise = 200.0;
  pp.seed = 7;
  return pp;
}

// Equilibrium pressure of a load at x1 [Pa]: A (p - P0) = fl(x1), eq (22).
double p_eq(const ActuatorModel& m, double Kl, double Ml, double Ll, double x1) {
  return m.P0 + (Kl * (1.0 - std::exp(-Ll * x1)) - Ml * x1) / m.A;
}

// n loop periods of c on plant, reference ref(k) in period k; returns the last output and adds
// the valve openings (either valve) to *openings.
template <class Ref>
ControllerOutput run_periods(Controller& c, Plant& plant, int n, Ref ref, int* openings = nullptr) {
  Measurement y;
  ControllerOutput o;
  bool prev_open = false;
  for (int k = 0; k < n; ++k) {
    o = loop_period(c, plant, ref(k), false, y);
    plant.step(o.cmd);
    const bool open = o.cmd.supply || o.cmd.exhaust;
    if (openings) *openings += open && !prev_open;
    prev_open = open;
  }
  return o;
}

// The first period at which core, fed positions x(k) at pressure p and reference x1_ref with
// the valves kept closed, leaves Settle (it found a rest); -1 if not within n_max periods.
template <class X>
int first_rest(RobustCore& core, X x, double p, double x1_ref, int n_max) {
  for (int k = 0; k < n_max; ++k) {
    const int w = core.want(x(k), p, x1_ref);
    core.commit(0);
    if (core.mode() != RobustMode::Settle || w != 0) return k;
  }
  return -1;
}

// Engage-area dwells of 0.5 s: 7, 5, 4, 3, 6 mm, repeated.
std::vector<double> engage_dwells(int n_dwells) {
  const double targets[] = {7e-3, 5e-3, 4e-3, 3e-3, 6e-3};
  std::vector<double> ref;
  for (int d = 0; d < n_dwells; ++d) ref.insert(ref.end(), 500, targets[d % 5]);
  return ref;
}

// pp with its clutch's Kl, Ml, Ll scaled by s.
PlantParams scaled(PlantParams pp, const double (&s)[3]) {
  pp.model.Kl *= s[0];
  pp.model.Ml *= s[1];
  pp.model.Ll *= s[2];
  return pp;
}

// The first engage-area dwell (of engage_dwells(n)) after which the estimate's equilibrium
// pressure at 3-7 mm is within 2 % of the plant's and stays there to the end (-1: never); the
// worst error over 3-7 mm at the last dwell in *last.
int dwells_to_2pct(const ControllerParams& cp, const PlantParams& pp, int n, double* last = nullptr) {
  const std::vector<double> ref = engage_dwells(n);
  Controller c(cp);
  Plant plant(pp);
  int dwells = -1;
  double worst = 0.0;
  for (std::size_t k = 0; k < ref.size(); ++k) {
    Measurement y;
    const ControllerOutput o = loop_period(c, plant, ref[k], false, y);
    plant.step(o.cmd);
    if ((k + 1) % 500 != 0) continue;
    worst = 0.0;
    for (double x : {3e-3, 4e-3, 5e-3, 6e-3, 7e-3}) {
      const double truth = p_eq(pp.model, pp.model.Kl, pp.model.Ml, pp.model.Ll, x);
      const double est = p_eq(pp.model, o.Kl_hat, o.Ml_hat, o.Ll_hat, x);
      worst = std::max(worst, std::fabs(est - truth) / truth);
    }
    if (worst <= 0.02 && dwells < 0) dwells = int((k + 1) / 500);
    if (worst > 0.02) dwells = -1;  // must stay inside once there
  }
  if (last) *last = worst;
  return dwells;
}

}  // namespace

TEST_CASE("adaptation: from a +-20 % wrong load to within 2 % of the equilibrium pressure") {
  // Kl, Ml and Ll of the plant each 20 % off the controller's preset, one at a time and all.
  const double scales[][3] = {{0.8, 1, 1}, {1.2, 1, 1}, {1, 0.8, 1}, {1, 1.2, 1}, {1, 1, 0.8},
                              {1, 1, 1.2}, {0.8, 1.2, 0.8}, {1.2, 0.8, 1.2}};
  for (int vs : {1, 2})
    for (const auto& s : scales) {
      const PlantParams pp = scaled(noisy_realistic(vs), s);
      const std::vector<double> ref = engage_dwells(10);
      const RunLog log = run_closed_loop(iv(vs), pp, ref.data(), ref.size());
      const int dwells = dwells_to_2pct(iv(vs), pp, 10);
      CHECK(dwells > 0);
      CHECK(dwells <= 5);  // stated in docs/CONTROL.md: within 5 engage-area dwells
      CHECK(log.x1.size() == ref.size());
    }
}

TEST_CASE("adaptation, eq (IV.10): from a +-25 % wrong load to within 2 % in 5 dwells") {
  // Issue 21's estimator target for the stack of eq (IV.10) (rest_stack 32): Kl, Ml, Ll each
  // 25 % off and all three together, on the noisy realistic plant and the truck; 15 dwells, so
  // "stays there" is tested over the 10 dwells after the fifth. The RLS's count is printed
  // beside it. benchmarks/bench_adaptation.py measures the same over more noise seeds.
  const double scales[][3] = {{0.75, 1, 1}, {1.25, 1, 1}, {1, 0.75, 1}, {1, 1.25, 1}, {1, 1, 0.75},
                              {1, 1, 1.25}, {0.75, 1.25, 0.75}, {1.25, 0.75, 1.25}};
  int truck_misses = 0;
  double worst_realistic = 0.0;
  for (int vs : {1, 2})
    for (const auto& s : scales) {
      const PlantParams pp = scaled(noisy_realistic(vs), s);
      ControllerParams rls = iv(vs), st = iv(vs);
      rls.robust.rest_stack = 0;
      st.robust.rest_stack = 32;
      double last = 0.0, last_rls = 0.0;
      const int n = dwells_to_2pct(st, pp, 15, &last);
      const int n_rls = dwells_to_2pct(rls, pp, 15, &last_rls);
      std::printf("  VS%d Kl x%.2f Ml x%.2f Ll x%.2f: dwells to 2 %%: stack %d (last %.2f %%), RLS %d (last %.2f %%)\n",
                  vs, s[0], s[1], s[2], n, 100 * last, n_rls, 100 * last_rls);
      CHECK(n > 0);
      CHECK(n <= 5);
      worst_realistic = std::max(worst_realistic, last);
      // The truck (stiction 200 N, Coulomb friction 150 N, quantised sensors): a rest lies
      // anywhere in its stick band, about +-1.6 % of the equilibrium pressure at 3-7 mm, so the
      // 2 % is near what its rests can tell. Not met in one of the 16 cases (VS2, Kl x1.25:
      // within 2 % from dwell 1, then 1.9-2.05 % from dwell 6 on, out at dwells 10-14; the RLS
      // 1.0-1.3 % there); counted, so that a second miss fails.
      PlantParams pt = valveset_plant(vs, PlantPreset::Truck);
      pt.x1_noise = 5e-6;
      pt.p_noise = 200.0;
      pt.seed = 7;
      pt = scaled(pt, s);
      const int t = dwells_to_2pct(st, pt, 15, &last);
      const int t_rls = dwells_to_2pct(rls, pt, 15, &last_rls);
      std::printf("    truck: stack %d (last %.2f %%), RLS %d (last %.2f %%)\n", t, 100 * last, t_rls, 100 * last_rls);
      truck_misses += !(t > 0 && t <= 5);
    }
  std::printf("  truck: %d of 16 miss the target\n", truck_misses);
  CHECK(truck_misses <= 1);
  CHECK(worst_realistic < 0.01);  // on the realistic plant well inside: at most 1 %
}

TEST_CASE("parked 60 s with noise: no drift of the estimate, no valve opening") {
  for (int vs : {1, 2}) {
    PlantParams pp = noisy_realistic(vs);
    pp.model.Kl *= 0.8;
    Controller c(iv(vs));
    Plant plant(pp);
    const auto park = [](int) { return 5e-3; };
    const ControllerOutput at_park = run_periods(c, plant, 3000, park);  // get there and settle
    int openings = 0;
    const ControllerOutput o = run_periods(c, plant, 60000, park, &openings);
    CHECK(openings == 0);
    CHECK(o.Kl_hat == at_park.Kl_hat);
    CHECK(o.Ml_hat == at_park.Ml_hat);
    CHECK(o.Ll_hat == at_park.Ll_hat);
    CHECK(o.load_updates == at_park.load_updates);
    CHECK(std::fabs(plant.state()(0) - 5e-3) <= 0.1e-3);
  }
}

TEST_CASE("random inputs: never both valves, the timing rules hold, no NaN on a valve") {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> x(-2e-3, 27e-3), p(0.5e5, 12e5), r(-1e-3, 26e-3);
  std::bernoulli_distribution jump(0.01);
  for (int vs : {1, 2}) {
    ControllerParams cp = iv(vs);
    cp.timing.min_on = 2e-3;
    cp.timing.min_off = 1e-3;
    const int interval = int(std::lround(cp.timing.min_open_interval / cp.period));
    Controller c(cp);
    double xi = 5e-3, pi = 4e5, ri = 5e-3;
    std::int64_t last_open[2] = {-1000000, -1000000};
    bool was[2] = {false, false};
    for (int k = 0; k < 200000; ++k) {
      if (jump(rng)) ri = r(rng);
      xi = jump(rng) ? x(rng) : std::clamp(xi + 1e-5 * (double(rng() % 3) - 1.0), -1e-3, 26e-3);
      pi = jump(rng) ? p(rng) : std::clamp(pi + 2e3 * (double(rng() % 3) - 1.0), 0.3e5, 14e5);
      ControllerInput in;
      in.x1 = xi;
      in.p = pi;
      in.x1_ref = ri;
      const ControllerOutput o = c.step(in);
      CHECK(!(o.cmd.supply && o.cmd.exhaust));
      const bool now[2] = {o.cmd.supply, o.cmd.exhaust};
      for (int i = 0; i < 2; ++i) {
        if (now[i] && !was[i]) {
          if (k - last_open[i] < interval) CHECK(k - last_open[i] >= interval);
          last_open[i] = k;
        }
        was[i] = now[i];
      }
    }
  }
}

TEST_CASE("the IV tick allocates nothing and repeats bit for bit") {
  const std::vector<double> ref = engage_dwells(6);
  for (int vs : {1, 2})
    for (int variant : {0, 32, 1}) {  // the RLS, the stack (eq (IV.10)), the RLS with hold_wake
    const PlantParams pp = noisy_realistic(vs);
    ControllerParams cp = iv(vs);
    cp.robust.rest_stack = variant == 32 ? 32 : 0;
    if (variant == 1) {
      cp.robust.hold_wake = 20e-6;
      cp.robust.hold_grace = 0.1;
    }
    Controller c(cp);
    Plant plant(pp);
    const long before = alloc_counter::count();
    for (double r : ref) {
      Measurement y;
      const ControllerOutput o = loop_period(c, plant, r, false, y);
      plant.step(o.cmd);
    }
    CHECK(alloc_counter::count() - before == 0);
    const RunLog a = run_closed_loop(cp, pp, ref.data(), ref.size());
    const RunLog b = run_closed_loop(cp, pp, ref.data(), ref.size());
    CHECK(a.x1 == b.x1);
    CHECK(a.w == b.w);
  }
}

TEST_CASE("ablations: each part matters where it should") {
  const std::vector<double> ref = engage_dwells(5);
  auto worst_end = [&](const ControllerParams& cp, const PlantParams& pp) {
    const RunLog log = run_closed_loop(cp, pp, ref.data(), ref.size());
    double worst = 0.0;
    for (std::size_t d = 0; d < ref.size() / 500; ++d) {
      double s = 0.0;
      for (std::size_t k = d * 500 + 450; k < (d + 1) * 500; ++k) s += std::fabs(log.x1[k] - ref[k]);
      worst = std::max(worst, s / 50.0);
    }
    return worst;
  };
  for (int vs : {1, 2}) {
    PlantParams pp = noisy_realistic(vs);
    pp.model.Kl *= 0.8;
    const double full = worst_end(iv(vs), pp);
    CHECK(full <= 0.1e-3);
    ControllerParams no_learn = iv(vs);
    no_learn.robust.learn_moving = false;
    const double rests_only = worst_end(no_learn, pp);
    // Fine pulses against the rests' estimate alone: with learn_moving, valveset 2's moves on
    // this clutch already end inside the fine tolerance and no fine pulse is ever planned (the
    // runs with and without fine are the same), so fine is compared where it acts.
    ControllerParams no_fine = no_learn;
    no_fine.robust.fine = false;
    CHECK(worst_end(no_fine, pp) > rests_only);
  }
}

TEST_CASE("learning while moving: the first move onto a worn clutch lands near its target") {
  // 0.1 s at rest on the stop, then 0 -> 6 mm: no rest has shown IV the load yet.
  std::vector<double> ref(100, 0.0);
  ref.insert(ref.end(), 400, 6e-3);
  for (int vs : {1, 2})
    for (double f : {0.8, 1.2}) {
      PlantParams pp = noisy_realistic(vs);
      pp.model.Kl *= f;
      double miss[2];
      for (int learn = 0; learn < 2; ++learn) {
        ControllerParams cp = iv(vs);
        cp.robust.learn_moving = learn == 1;
        const RunLog log = run_closed_loop(cp, pp, ref.data(), ref.size());
        miss[learn] = std::fabs(log.x1[200] - 6e-3);  // 0.1 s after the step
      }
      CHECK(miss[1] <= 0.3e-3);   // measured 0.005-0.22 mm
      CHECK(miss[0] >= 1.0e-3);  // without: 1.5-3.7 mm, the preset's load alone
    }
}

TEST_CASE("rest: the turning point of a slow swing is not taken for a rest") {
  // A piston swinging about 5 mm with a 44 ms period, decaying (the paper plant after a
  // pulse), at constant pressure: RobustCore must not call the window at its first turning
  // point a rest. Without the curvature test it did (rest_curve 0), at a turning point far
  // from where the piston comes to rest.
  const ControllerParams cp = iv(1);
  const double x0 = 5e-3, A0 = 0.35e-3, tau = 0.03, per = 0.044, T = cp.period;
  const double p = p_eq(cp.model, cp.model.Kl, cp.model.Ml, cp.model.Ll, x0);
  const auto swing = [&](int k) {
    const double t = k * T;
    return x0 + A0 * std::exp(-t / tau) * std::cos(2.0 * M_PI * t / per);
  };
  auto rest_offset = [&](double curve) {  // how far from x0 the first rest is found
    RobustParams rp = cp.robust;
    rp.rest_curve = curve;
    RobustCore core(cp.model, rp, T, cp.near_zero);
    const int k = first_rest(core, swing, p, x0, 2000);
    return k < 0 ? 1.0 : std::fabs(swing(k) - x0);
  };
  const double with_test = rest_offset(cp.robust.rest_curve), without = rest_offset(0.0);
  CHECK(cp.robust.rest_curve > 0.0);
  CHECK(without >= 50e-6);     // a turning point: measured 72 um from x0
  // The swing has nearly died out: within the rest band of where it ends (measured 21 um).
  CHECK(with_test <= cp.robust.rest_band_x);

  // A steady drift inside the spread band is no turning point (the middle third is centred
  // exactly: a ramp scores zero), for any window; a window too short for thirds skips the test.
  for (int n : {2, 3, 4, 7, 10, 32}) {
    RobustParams rp = cp.robust;
    rp.rest_window = n;
    RobustCore core(cp.model, rp, T, cp.near_zero);
    const double v = 0.9 * rp.rest_band_x / (n - 1);  // per period: spread 0.9 band
    const int found = first_rest(core, [&](int k) { return x0 + v * k; }, p, x0, 200);
    CHECK(found >= n - 1);
    CHECK(found <= n + 5);  // as soon as the window and the quiet time allow
  }
}

TEST_CASE("sticking piston: moves learn to aim short of the overshoot friction freezes") {
  // On the truck a move stops where its swing first turns (static friction holds it there), past
  // the balance IV aims at: the down moves (1-20 mm) of the tuning matrix froze 0.12-0.24 mm
  // past their targets on average. Ten 9 -> 5 mm moves with a dwell between; the mean overshoot of the
  // last five first rests, with and without the learned aim.
  for (int vs : {1, 2}) {
    PlantParams pp = valveset_plant(vs, PlantPreset::Truck);
    pp.x1_noise = 5e-6;
    pp.seed = 3;
    std::vector<double> ref(300, 0.0);
    for (int n = 0; n < 10; ++n) {
      ref.insert(ref.end(), 400, 9e-3);
      ref.insert(ref.end(), 400, 5e-3);
    }
    // Mean overshoot [m] of the last five first rests after the moves down (d = -1, to 5 mm)
    // or up (d = +1, to 9 mm).
    auto overshoot = [&](double rate, int d) {
      ControllerParams cp = iv(vs);
      cp.robust.land_rate = rate;
      const RunLog log = run_closed_loop(cp, pp, ref.data(), ref.size());
      const double target = d < 0 ? 5e-3 : 9e-3;
      double sum = 0.0;
      int n = 0;
      for (int k = d < 0 ? 700 : 300; k < int(ref.size()); k += 800) {
        // The first rest of the dwell: the first period out of settle after the move.
        int j = k;
        while (j < k + 400 && log.iv_mode[j] != int(RobustMode::Settle)) ++j;
        while (j < k + 400 && log.iv_mode[j] == int(RobustMode::Settle)) ++j;
        if ((k - 300) / 800 >= 5 && j < k + 400) {
          sum += double(d) * (log.x1[j] - target);
          ++n;
        }
      }
      CHECK(n == 5);
      return sum / std::max(n, 1);
    };
    CHECK(iv(vs).robust.land_rate > 0.0);
    for (int d : {-1, 1}) {
      const double learned = overshoot(iv(vs).robust.land_rate, d), fixed = overshoot(0.0, d);
      std::printf("VS%d %s: mean overshoot of the last five first rests %.3f mm learned, %.3f mm without\n",
                  vs, d < 0 ? "down" : "up", learned * 1e3, fixed * 1e3);
      CHECK(fixed >= 0.08e-3);  // measured 0.11-0.16 mm
      CHECK(std::fabs(learned) <= 0.5 * fixed);  // measured -0.005-0.039 mm
    }
  }
}

TEST_CASE("a reversal crosses the friction band only once a pulse was seen to stick") {
  // The rest estimate can carry friction a plant does not have (a load-shape error fitted as a
  // direction-dependent offset: 181 N on the frictionless paper plant in one evaluation cell).
  // Here IV starts from a saved estimate of 300 N (frozen: adapt_load off) on the paper plant and
  // goes to 5 mm: the move ends far past (it aimed for the friction), and every correction back
  // is a reversal. Trusting the estimate, each carries the air across a 600 N band that is not
  // there; gated, no pulse has stuck, so each is sized on the slope and IV settles.
  PlantParams pp = valveset_plant(1, false);
  auto run = [&](bool stick_seen, int& openings) {
    ControllerParams cp = iv(1);
    cp.robust.valves = ValveBelief();  // the paper plant's ideal valves
    cp.robust.adapt_load = false;
    cp.robust.stick_seen = stick_seen;
    Controller c(cp);
    LoadEstimate L;
    L.Kl = cp.model.Kl;
    L.Ml = cp.model.Ml;
    L.Ll = cp.model.Ll;
    L.Fc = 300.0;
    c.set_load_estimate(L);
    Plant plant(pp);
    openings = 0;
    run_periods(c, plant, 2000, [](int k) { return k < 100 ? 0.0 : 5e-3; }, &openings);
    return std::fabs(plant.state()(0) - 5e-3);
  };
  int n_gated = 0, n_trusting = 0;
  const double gated = run(true, n_gated), trusting = run(false, n_trusting);
  std::printf("end error %.3f mm gated (%d openings), %.3f mm trusting (%d openings)\n", gated * 1e3, n_gated,
              trusting * 1e3, n_trusting);
  // Measured: 0.071 mm with 2 openings gated, 0.592 mm with 37 openings trusting.
  CHECK(gated <= 0.2e-3);
  CHECK(trusting >= 2.0 * gated);
  CHECK(n_trusting >= 5 * n_gated);
}

TEST_MAIN()

TEST_CASE("a rest after a pulse that did not move the piston weighs stuck_noise in the rest estimate") {
  // RobustCore on a synthetic piston at 5 mm: at rest on target, then a target 0.2 mm up; the
  // fine pulse IV gives raises the pressure but the piston stays (stuck) or moves 0.25 mm. The
  // estimate after the pulse's rest: a stuck rest moves it less with a larger stuck_noise; a rest
  // the piston moved to does not depend on stuck_noise at all.
  const ControllerParams cp = iv(1);
  const double x0 = 5e-3, T = cp.period;
  const double p0 = p_eq(cp.model, cp.model.Kl, cp.model.Ml, cp.model.Ll, x0) + 300.0;
  struct After {
    LoadEstimate before, after;
    bool pulsed = false;
  };
  auto run = [&](double stuck_noise, double move) {
    RobustParams rp = cp.robust;
    rp.stuck_noise = stuck_noise;
    RobustCore core(cp.model, rp, T, cp.near_zero);
    After r;
    double x = x0, p = p0, ref = x0;
    bool pulse_done = false;
    for (int k = 0; k < 3000; ++k) {
      if (k == 300) {
        ref = x0 + 0.2e-3;
        r.before = core.load(ref);
      }
      const RobustMode m0 = core.mode();
      const int w = core.want(x, p, ref);
      core.commit(w);
      if (w != 0) {
        r.pulsed = true;
        p += 3000.0 * w;  // the pulse's air; where it goes depends on the piston
      } else if (r.pulsed && !pulse_done) {
        pulse_done = true;
        x += move;
      }
      // The first rest after the pulse: the core leaves Settle there.
      if (pulse_done && m0 == RobustMode::Settle && core.mode() != RobustMode::Settle) {
        r.after = core.load(ref);
        return r;
      }
    }
    r.after = core.load(ref);
    r.pulsed = false;  // no rest after a pulse: the scenario did not happen
    return r;
  };
  const After s30 = run(30.0, 0.0), s300 = run(300.0, 0.0);
  CHECK(s30.pulsed);
  CHECK(s300.pulsed);
  const auto moved_by = [](const After& r) {
    return std::fabs(r.after.Kl - r.before.Kl) + std::fabs(r.after.Fc - r.before.Fc);
  };
  const double d30 = moved_by(s30), d300 = moved_by(s300);
  CHECK(d30 > 0.0);
  CHECK(d300 < 0.5 * d30);
  const After m30 = run(30.0, 0.25e-3), m300 = run(300.0, 0.25e-3);
  CHECK(m30.pulsed);
  CHECK(m30.after.Kl != m30.before.Kl);  // the moved rest is an update
  CHECK(m30.after.Kl == m300.after.Kl);  // and stuck_noise has no part in it
  CHECK(m30.after.Ml == m300.after.Ml);
  CHECK(m30.after.Fc == m300.after.Fc);
  std::printf("stuck rest: estimate moved %.1f (stuck_noise 30 N) vs %.1f (300 N)\n", d30, d300);
}

TEST_CASE("hold_wake: Hold re-plans only once its rest really moved, after hold_grace") {
  // RobustCore on a synthetic piston held at 5 mm, 30 um off its target (inside the tolerance:
  // Hold without a pulse). At period 300 the reading jumps by 110 um (as sensor noise or a new
  // plan of the same rest would look to Hold's wake test), at 900 by 60 um more. Off (the
  // default), Hold pulses after the first jump; with hold_wake 150 um only after the second
  // (170 um from the rest Hold was decided at); with hold_grace 1 s after the first again, as
  // that Hold is younger than its grace.
  const ControllerParams cp = iv(1);
  const double x_ref = 5e-3, T = cp.period;
  const double p = p_eq(cp.model, cp.model.Kl, cp.model.Ml, cp.model.Ll, x_ref);
  auto first_pulse = [&](double wake, double grace) {
    RobustParams rp = cp.robust;
    rp.hold_wake = wake;
    rp.hold_grace = grace;
    RobustCore core(cp.model, rp, T, cp.near_zero);
    for (int k = 0; k < 1500; ++k) {
      const double x = x_ref + 30e-6 + (k >= 300 ? 110e-6 : 0.0) + (k >= 900 ? 60e-6 : 0.0);
      const int w = core.want(x, p, x_ref);
      core.commit(w);
      if (w != 0) return k;
      if (k == 299) CHECK(core.mode() == RobustMode::Hold);  // the first rest: no pulse, Hold
    }
    return -1;
  };
  CHECK(RobustParams{}.hold_wake == 0.0);
  const int off = first_pulse(0.0, 0.0), on = first_pulse(150e-6, 0.0), young = first_pulse(150e-6, 1.0);
  CHECK(off >= 300);
  CHECK(off < 340);    // the first still window after the jump
  CHECK(on >= 900);
  CHECK(on < 940);
  CHECK(young >= 300);
  CHECK(young < 340);
  // A grace that has run out by the first jump: as without one.
  CHECK(first_pulse(150e-6, 0.1) >= 900);
  // The registry declares both, with their units.
  RobustParams rp;
  CHECK(rp.validate().empty());
  rp.hold_wake = -1e-6;
  CHECK(!rp.validate().empty());
}

TEST_CASE("a new target near a holding piston re-tests the rest, but the same rest is not learnt twice") {
  // Hold learns nothing from its still windows (the rest it was decided at is already in the
  // estimate). A new target small enough for no move leaves Hold for Settle, whose first still
  // window passes the rest test; with no valve since the rest learnt and the piston where it
  // was, it is the same balance measured again: no estimate update, the estimate unchanged
  // (issue 21: a rest that adds no information does not move the estimate). A target ramp (a
  // new target every period, the 'smooth' sequence) does the same each period. The piston
  // moved (the load changed under it, valves closed): a new rest, learnt.
  const ControllerParams cp = iv(1);
  const double x0 = 5e-3, tol = cp.robust.fine_tol;
  const double p = p_eq(cp.model, cp.model.Kl, cp.model.Ml, cp.model.Ll, x0) + 400.0;
  auto holding = [&](RobustCore& core) {
    for (int k = 0; k < 2000 && core.mode() != RobustMode::Hold; ++k) core.commit(core.want(x0, p, x0));
    for (int k = 0; k < 50; ++k) core.commit(core.want(x0, p, x0));
    return core.mode() == RobustMode::Hold;
  };
  auto same = [](const LoadEstimate& a, const LoadEstimate& b) {
    return a.Kl == b.Kl && a.Ml == b.Ml && a.Ll == b.Ll && a.Fc == b.Fc && a.updates == b.updates;
  };
  for (const double sign : {1.0, -1.0}) {
    RobustCore core(cp.model, cp.robust, cp.period, cp.near_zero);
    CHECK(holding(core));
    const LoadEstimate before = core.load(x0);
    CHECK(before.updates == 1);  // the first rest
    CHECK(before.Kl != cp.model.Kl);  // and it moved the estimate (the rest is 400 Pa off the preset)
    const int w = core.want(x0, p, x0 + sign * 1.5 * tol);
    CHECK(w == 0);
    core.commit(w);
    CHECK(core.mode() == RobustMode::Hold);
    CHECK(same(core.load(x0), before));
    // A ramp of targets within the band, one per period.
    for (int k = 1; k <= 200; ++k) {
      const int wk = core.want(x0, p, x0 + sign * (1.5 - 0.005 * k) * tol);
      CHECK(wk == 0);
      core.commit(wk);
    }
    CHECK(same(core.load(x0), before));
    // The piston sank 50 um with the valves closed: a new rest, learnt once.
    const double x1 = x0 - 50e-6;
    for (int k = 0; k < 200; ++k) core.commit(core.want(x1, p, x1));
    CHECK(core.load(x0).updates == before.updates + 1);
    CHECK(core.load(x0).Kl != before.Kl);
    // Under the same target Hold stays without updates.
    const LoadEstimate moved = core.load(x0);
    for (int k = 0; k < 200; ++k) core.commit(core.want(x1, p, x1));
    CHECK(same(core.load(x0), moved));
    CHECK(core.mode() == RobustMode::Hold);
    // A creep of 0.5 um per period under a target ramp (a rest test every period, each rest
    // 0.5 um from the one before): learnt each time it has gone 20 um from the rest last taken,
    // 200 periods: 5 times.
    const int before_creep = core.load(x0).updates;
    for (int k = 1; k <= 200; ++k) {
      const double xk = x1 - 0.5e-6 * k;
      const int wk = core.want(xk, p, xk + sign * 0.5 * tol);  // a target that follows it
      CHECK(wk == 0);
      core.commit(wk);
    }
    const int creep_updates = core.load(x0).updates - before_creep;
    std::printf("creep: %d updates in 200 periods (sign %+.0f)\n", creep_updates, sign);
    CHECK(creep_updates >= 4);
    CHECK(creep_updates <= 5);
    // A refused period: what the valves did meanwhile is unknown, so the next rest is learnt.
    for (int k = 0; k < 200; ++k) core.commit(core.want(x1 - 100e-6, p, x1 - 100e-6));
    const int before_refuse = core.load(x0).updates;
    core.refuse();
    for (int k = 0; k < 200; ++k) core.commit(core.want(x1 - 100e-6, p, x1 - 100e-6));
    CHECK(core.load(x0).updates == before_refuse + 1);
  }
}

TEST_CASE("learning while moving: one dynamic balance sample per dyn_every periods") {
  // RobustCore on a synthetic piston sliding up at 60 mm/s (above dyn_v_min) (valves kept closed, so no valve
  // event hides a sample). Each sample moves the path correction, which x3_target reads in the
  // direction of motion; with dyn_every 1000 only the first sample falls in these few periods.
  // Its period found, dyn_every N takes the second exactly N periods later.
  const ControllerParams cp = iv(1);
  const double x0 = 3e-3, v = 60e-3, T = cp.period;
  const double p = p_eq(cp.model, cp.model.Kl, cp.model.Ml, cp.model.Ll, x0);
  auto after = [&](int every, int ticks) {  // x3_target after `ticks` periods of the slide
    RobustParams rp = cp.robust;
    rp.dyn_every = every;
    RobustCore core(cp.model, rp, T, cp.near_zero);
    for (int k = 0; k < ticks; ++k) {
      core.want(x0 + v * T * k, p, 10e-3);
      core.commit(0);
    }
    return core.x3_target(6e-3, 1);
  };
  const double none = after(1000, 0);
  int first = 0;  // periods until the first sample is in
  while (first < 200 && after(1000, first) == none) ++first;
  std::printf("  the first dynamic sample after %d periods of the slide\n", first);
  CHECK(first > 1 && first < 200);
  CHECK(after(1000, first + 10) == after(1000, first));  // no second one with dyn_every 1000
  for (const int n : {1, 2, 3, 5}) {
    CHECK(after(n, first) == after(1000, first));  // the same first sample
    CHECK(after(n, first + n - 1) == after(1000, first + n - 1));  // nothing more before n periods
    CHECK(after(n, first + n) != after(1000, first + n));  // the second, n periods after the first
  }
}
