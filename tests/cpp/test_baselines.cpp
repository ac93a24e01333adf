// The baseline controllers PID and SMC (controller/baselines.hpp) through Controller::step: they
// position the paper plant, obey the valve timing rules whatever they are fed, refuse bad input
// like I-IV and repeat bit for bit (their tick allocating nothing: test_no_alloc.cpp).
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <stdexcept>
#include <vector>

#include "check.hpp"
#include "sim/closed_loop.hpp"

using namespace clutchctl;

namespace {
const ControllerType kBaselines[] = {ControllerType::Pid, ControllerType::Smc};

bool refused(OffReason r) {
  return r == OffReason::BadReference || r == OffReason::BadPosition ||
         r == OffReason::BadPressure || r == OffReason::BadVelocity;
}

// Replays the commands of a run against the timing rules, in whole periods as ValveTiming counts
// them. Refused periods may close a valve early (the fail-safe); nothing may open early.
struct RuleChecker {
  std::int64_t interval, on, off, change;
  std::int64_t k = 0;
  bool open[2] = {false, false};
  std::int64_t opened[2] = {-1000000, -1000000}, closed[2] = {-1000000, -1000000};
  int violations = 0, both = 0;

  RuleChecker(const ValveTimingParams& t, double period)
      : interval(ticks(t.min_open_interval, period)), on(ticks(t.min_on, period)),
        off(ticks(t.min_off, period)), change(ticks(t.changeover, period)) {}
  static std::int64_t ticks(double s, double T) { return std::int64_t(std::ceil(s / T - 1e-9)); }

  void see(const ValveCommand& c, bool was_refused) {
    const bool now[2] = {c.supply, c.exhaust};
    if (now[0] && now[1]) ++both;
    const std::int64_t closed_before[2] = {closed[0], closed[1]};
    for (int i = 0; i < 2; ++i) {
      if (now[i] && !open[i]) {
        // The other valve closed, and for at least the changeover (closing this very period
        // counts as zero).
        const std::int64_t other_closed_for = open[1 - i] ? 0 : k - closed_before[1 - i];
        const bool other_ok = !now[1 - i] && (change == 0 || other_closed_for >= change);
        if (k - opened[i] < interval || k - closed[i] < off || !other_ok) ++violations;
        opened[i] = k;
      } else if (!now[i] && open[i]) {
        if (k - opened[i] < on && !was_refused) ++violations;
        closed[i] = k;
      }
    }
    open[0] = now[0];
    open[1] = now[1];
    ++k;
  }
};

std::vector<double> step_ref(double target, int n) { return std::vector<double>(std::size_t(n), target); }
}  // namespace

TEST_CASE("the rule checker catches early openings, short pulses and missing changeovers") {
  ValveTimingParams t;
  t.min_open_interval = 20e-3;
  RuleChecker r(t, 1e-3);
  for (ValveCommand c : {ValveCommand{true, false}, ValveCommand{}, ValveCommand{true, false}}) r.see(c, false);
  CHECK(r.violations == 1);
  ValveTimingParams t2;
  t2.min_on = 3e-3;
  t2.changeover = 2e-3;
  RuleChecker r2(t2, 1e-3);
  for (ValveCommand c : {ValveCommand{true, false}, ValveCommand{}, ValveCommand{false, true}}) r2.see(c, false);
  CHECK(r2.violations == 2);  // closed after 1 of 3 periods; exhaust 1 period after supply
  RuleChecker r3(t2, 1e-3);
  r3.see(ValveCommand{true, true}, false);
  CHECK(r3.both == 1);
}

TEST_CASE("each baseline brings the paper plant from 0 to 5 mm and holds it") {
  // The presets are tuned on the realistic plant (docs/BASELINES.md). On the paper's ideal
  // valves the PID keeps a limit cycle of about +-0.4 mm and the SMC stops at the edge of its
  // boundary layer: both stay within 0.6 mm from 0.5 s on.
  for (int vs : {1, 2})
    for (ControllerType t : kBaselines) {
      const int n = 2000;
      const std::vector<double> ref = step_ref(5e-3, n);
      const ControllerParams cp = valveset_controller(vs, t);
      const RunLog log = run_closed_loop(cp, valveset_plant(vs, false), ref.data(), ref.size());
      int reach = -1;
      for (int k = 0; k < n && reach < 0; ++k)
        if (std::fabs(log.x1[k] - 5e-3) < 0.4e-3) reach = k;
      double worst = 0.0;
      for (int k = 500; k < n; ++k) worst = std::fmax(worst, std::fabs(log.x1[k] - 5e-3));
      std::printf("  valveset %d %s: 0.4 mm band at %d ms, worst |e| after 0.5 s %.3f mm\n", vs,
                  t == ControllerType::Pid ? "PID" : "SMC", reach, worst * 1e3);
      CHECK(reach >= 0 && reach <= 100);
      CHECK(worst < 0.6e-3);
      if (t == ControllerType::Smc) {
        // At rest inside the boundary layer: lam e + kpress (p_eq(x1) - p_eq(x1_ref)) = +-phi
        // at most, so |e| <= phi / (lam + kpress dp_eq/dx1).
        const double slope = cp.model.dfl(5e-3) / cp.model.A;
        const double band = cp.smc.phi / (cp.smc.lam + cp.smc.kpress * slope);
        CHECK(std::fabs(log.x1[n - 1] - 5e-3) <= 1.05 * band);
        CHECK(log.reason[n - 1] == std::int8_t(OffReason::DeadBand));
      }
    }
}

TEST_CASE("random inputs: never both valves, the timing rules always hold") {
  std::mt19937_64 rng(20240909);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (ControllerType t : kBaselines)
    for (int vs : {1, 2})
      for (int variant = 0; variant < 3; ++variant) {
        ControllerParams cp = valveset_controller(vs, t);
        if (variant == 1) {
          cp.timing.min_on = 3e-3;
          cp.timing.min_off = 4e-3;
          cp.timing.changeover = 5e-3;
        } else if (variant == 2) {
          cp.timing.min_open_interval = 7e-3;
          cp.timing.shared_interval = false;
          cp.timing.min_on = 2e-3;
        }
        Controller c(cp);
        RuleChecker rules(cp.timing, cp.period);
        // Slowly wandering plausible inputs with jumps, bad samples and reference changes mixed
        // in, so that every branch of the laws is visited.
        double x1 = 5e-3, p = 3e5, ref = 5e-3;
        int changes = 0;
        ValveCommand prev;
        for (int k = 0; k < 40000; ++k) {
          x1 = std::fmin(25e-3, std::fmax(0.0, x1 + (u(rng) - 0.5) * 0.4e-3));
          p = std::fmin(9e5, std::fmax(1.0e5, p + (u(rng) - 0.5) * 2e4));
          if (u(rng) < 0.01) ref = u(rng) * 14e-3;
          if (u(rng) < 0.002) x1 = u(rng) * 25e-3;
          ControllerInput in;
          in.x1 = u(rng) < 0.003 ? std::nan("") : x1;
          in.p = u(rng) < 0.003 ? 20e5 : p;
          in.x1_ref = u(rng) < 0.003 ? -1.0 : ref;
          const ControllerOutput o = c.step(in);
          rules.see(o.cmd, refused(o.reason));
          changes += !(o.cmd == prev);
          prev = o.cmd;
        }
        CHECK(rules.both == 0);
        CHECK(rules.violations == 0);
        CHECK(changes > 100);  // the laws were really exercised
      }
}

TEST_CASE("bad input is refused with both valves closed") {
  for (ControllerType t : kBaselines) {
    Controller c(valveset_controller(1, t));
    for (int k = 0; k < 50; ++k) c.step({1e-3, 3e5, 8e-3});  // supplying towards 8 mm
    struct { ControllerInput in; OffReason why; } bad[] = {
        {{std::nan(""), 3e5, 8e-3}, OffReason::BadPosition},
        {{1e-3, std::nan(""), 8e-3}, OffReason::BadPressure},
        {{1e-3, 16e5, 8e-3}, OffReason::BadPressure},
        {{1e-3, 3e5, std::nan("")}, OffReason::BadReference},
        {{1e-3, 3e5, 0.03}, OffReason::BadReference},
        {{1e-3, 3e5, 8e-3, std::nan(""), true}, OffReason::BadVelocity},
    };
    for (const auto& b : bad) {
      const ControllerOutput o = c.step(b.in);
      CHECK(o.reason == b.why);
      CHECK(o.law == Law::Off);
      CHECK(!o.cmd.supply && !o.cmd.exhaust);
    }
  }
  ControllerParams cp = valveset_controller(1, ControllerType::Pid);
  cp.pid.frame = 0;
  bool threw = false;
  try { Controller c(cp); } catch (const std::invalid_argument&) { threw = true; }
  CHECK(threw);
  CHECK(cp.validate().rfind("pid.frame", 0) == 0);
  cp = valveset_controller(1, ControllerType::Smc);
  cp.smc.phi_off = 2.0 * cp.smc.phi;
  CHECK(cp.validate().rfind("smc.phi_off", 0) == 0);
  cp.smc.phi_off = 0.0;
  cp.smc.lam = std::nan("");
  CHECK(cp.validate().rfind("smc.lam", 0) == 0);
  // Each validates only when its type selects it.
  cp.type = ControllerType::Combined;
  CHECK(cp.validate().empty());
}

TEST_CASE("hold zone and release: DeadBand, NearZero, Global") {
  for (ControllerType t : kBaselines) {
    const ControllerParams cp = valveset_controller(1, t);
    Controller c(cp);
    // At rest on the target at its equilibrium pressure: hold.
    const double p_eq = p_equilibrium(cp.model, 5e-3);
    ControllerOutput o;
    for (int k = 0; k < 30; ++k) o = c.step({5e-3, p_eq, 5e-3});
    CHECK(o.reason == OffReason::DeadBand && o.law == Law::Off && o.cmd.w() == 0);
    // Far below the target: supply under the Global label.
    c.reset();
    o = c.step({0.0, cp.model.P0, 8e-3});
    CHECK(o.law == Law::Global && o.cmd.supply && o.w_law == 1);
    // On the rest stop with pressure to vent: no exhaust (the shared near-zero rule).
    c.reset();
    for (int k = 0; k < 30; ++k) o = c.step({0.1e-3, 3e5, 0.0});
    CHECK(o.reason == OffReason::NearZero && o.cmd.w() == 0 && o.w_law == -1);
  }
}

TEST_CASE("bit-identical repeat, also after reset") {
  for (ControllerType t : kBaselines)
    for (int vs : {1, 2}) {
      PlantParams pp = valveset_plant(vs, true);
      pp.x1_noise = 5e-6;
      pp.p_noise = 200.0;
      pp.seed = 7;
      std::vector<double> ref;
      for (int k = 0; k < 6000; ++k) ref.push_back(k < 300 ? 0.0 : (k / 700) % 3 == 0 ? 9e-3 : 4.5e-3);
      const ControllerParams cp = valveset_controller(vs, t);
      RunLog a = run_closed_loop(cp, pp, ref.data(), ref.size());
      RunLog b = run_closed_loop(cp, pp, ref.data(), ref.size());
      bool same = a.w == b.w && a.reason == b.reason && a.law == b.law;
      for (std::size_t k = 0; k < a.x1.size() && same; ++k)
        same = std::memcmp(&a.x1[k], &b.x1[k], sizeof(double)) == 0 &&
               std::memcmp(&a.p[k], &b.p[k], sizeof(double)) == 0;
      CHECK(same);
      // Reset is a fresh controller once the valves have rested past every timing limit (reset
      // keeps the valve timing history: a valve opened just before it may not reopen early).
      Controller c1(cp), c2(cp);
      std::mt19937_64 rng(3);
      std::uniform_real_distribution<double> u(0.0, 1.0);
      for (int k = 0; k < 3000; ++k) c1.step({u(rng) * 20e-3, 1e5 + u(rng) * 5e5, u(rng) * 12e-3});
      for (int k = 0; k < 40; ++k) c1.step({5e-3, 2e5, std::nan("")});  // refused: both closed, 40 ms
      c1.reset();
      bool same_reset = true;
      for (int k = 0; k < 3000; ++k) {
        const ControllerInput in{u(rng) * 20e-3, 1e5 + u(rng) * 5e5, 5e-3};
        const ControllerOutput o1 = c1.step(in), o2 = c2.step(in);
        same_reset = same_reset && o1.cmd == o2.cmd && o1.reason == o2.reason &&
                     std::memcmp(&o1.x3_err, &o2.x3_err, sizeof(double)) == 0;
      }
      CHECK(same_reset);
    }
}

TEST_MAIN()

TEST_CASE("PID: a PWM frame lasts `frame` periods, its pulse the first duty x frame of them") {
  // A constant pressure error of 0.52 / duty_gain: a duty of 0.52, lround(0.52 x 20) = 10 periods
  // of supply, then 10 closed, and the next frame the same (the frame is valveset II's 20 ms
  // opening interval: one period short, the PID would ask to reopen every 19 ms).
  for (int frame : {20, 7}) {
    ControllerParams cp = valveset_controller(1, ControllerType::Pid);
    cp.pid.frame = frame;
    PidCore pid(cp.model, cp.pid, cp.period);
    const double x1 = 5e-3, p = p_equilibrium(cp.model, x1) - 0.52 / cp.pid.duty_gain;
    const int on = int(std::lround(0.52 * frame));
    int mismatches = 0;
    for (int k = 0; k < 3 * frame; ++k) {
      const BaselineWant b = pid.want(x1, 0.0, p, x1);
      if (b.w != (k % frame < on ? 1 : 0) || b.hold) ++mismatches;
    }
    CHECK(mismatches == 0);
  }
}
