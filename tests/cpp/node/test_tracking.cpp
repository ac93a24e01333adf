// The tracking monitor (its stroke limit and its creep rule) and the slow-drift monitor, on their
// own (cpp/node/tracking.hpp; docs/SAFETY.md, "Tracking and slow drift"): hand-made positions and
// commands, each case stating one documented rule. The fault matrix and test_rationality judge the
// same monitors in closed loop against the plant; these cases pin the rules themselves (written
// for the mutation campaign, docs/TESTING.md, "The survivors").
#include <algorithm>
#include <cmath>
#include <string>

#include "check.hpp"
#include "node/tracking.hpp"

using namespace clutchctl;
using namespace clutchctl::node;

// Both sides printed on a failure.
#define CHECK_EQ(a, b)                                                                               \
  do {                                                                                               \
    const auto va_ = (a);                                                                            \
    const auto vb_ = (b);                                                                            \
    if (!(va_ == vb_))                                                                               \
      check::fail(__FILE__, __LINE__, std::string(#a " == " #b ": ") + check::fmt(va_) + " vs " + check::fmt(vb_)); \
  } while (0)

namespace {

struct Monitors {
  TrackingParams t;
  RationalityParams r;
  ControllerParams c;
  explicit Monitors(int valveset) : c(valveset_controller(valveset)) {}
  TrackingMonitor tracking() const { return TrackingMonitor(t, r, c); }
};

// The pressure reading that holds the load at x1 (model (1) at rest, the monitor's model): with
// it a moving piston's force balance stays where it was, so the force creep does not judge.
double p_held(const Monitors& cfg, double x1) { return cfg.c.model.P0 + cfg.c.model.fl(x1) / cfg.c.model.A; }

// Ticks until the monitor trips (0: not within n), x1 and the commands fixed.
int ticks_to_trip(TrackingMonitor& m, double x1, double ref, bool supply, bool exhaust, int n,
                  double p = 4e5) {
  for (int k = 1; k <= n; ++k)
    if (m.tick(x1, p, ref, supply, exhaust)) return k;
  return 0;
}

// A piston moving at `rate` [m/s] from x0, valves closed, the pressure reading holding its load
// plus `ramp` [Pa/s] since the start: the tick it trips on (0: not in n).
int creep_trip(TrackingMonitor& m, const Monitors& cfg, double x0, double rate, double ref, int n,
               double ramp = 0.0, double dt = 1e-3) {
  for (int k = 1; k <= n; ++k) {
    const double x1 = x0 + rate * dt * (k - 1);
    if (m.tick(x1, p_held(cfg, x1) + ramp * dt * (k - 1), ref, false, false)) return k;
  }
  return 0;
}

}  // namespace

TEST_CASE("tracking: an episode's limit is the slower direction's stroke time, as docs/SAFETY.md gives it") {
  // docs/SAFETY.md: valveset I 1153 ticks for a 12 mm target, 1165 at 5 mm, 1328 at 2 mm, 1691 at
  // 0.5 mm; valveset II 1206, 1195, 1295, 1607.
  const double targets[4] = {12e-3, 5e-3, 2e-3, 0.5e-3};
  const int want[2][4] = {{1153, 1165, 1328, 1691}, {1206, 1195, 1295, 1607}};
  for (int vs = 1; vs <= 2; ++vs) {
    const Monitors cfg(vs);
    for (int i = 0; i < 4; ++i) {
      TrackingMonitor m = cfg.tracking();
      const int limit = std::max(m.limit_ticks(), m.exhaust_limit(targets[i]));
      CHECK_EQ(limit, want[vs - 1][i]);
      // Below the target, supply commanded every tick, the piston not moving: the trip is on the
      // first tick beyond the limit, and it is the stroke rule's, not the creep rule's.
      CHECK_EQ(ticks_to_trip(m, targets[i] - 1.5e-3 < 0.0 ? 0.0 : targets[i] - 1.5e-3, targets[i], true, false, 5000),
               targets[i] >= 1.5e-3 ? limit + 1 : 0);
      if (targets[i] >= 1.5e-3) {
        CHECK(!m.creep_tripped());
        CHECK_EQ(m.run(), limit + 1);
        CHECK(m.max_ratio() > 1.0);
      }
      // Above the target, exhaust commanded: the same limit.
      TrackingMonitor up = cfg.tracking();
      CHECK_EQ(ticks_to_trip(up, targets[i] + 1.5e-3, targets[i], false, true, 5000), limit + 1);
    }
  }
  // On valveset I the exhaust's limit is the larger at these targets (the supply's is the same for all).
  TrackingMonitor m = Monitors(1).tracking();
  CHECK_EQ(m.exhaust_limit(12e-3), 1153);
  CHECK_EQ(m.exhaust_limit(0.5e-3), 1691);
  CHECK(m.limit_ticks() > 0 && m.limit_ticks() < 1153);
}

TEST_CASE("tracking: only ticks commanded towards the target count, and within the band nothing does") {
  const Monitors cfg(1);
  const double ref = 12e-3, below = 10e-3;
  TrackingMonitor m = cfg.tracking();
  // Below the target: exhaust (away) or nothing commanded never counts.
  CHECK_EQ(ticks_to_trip(m, below, ref, false, true, 3000), 0);
  CHECK_EQ(ticks_to_trip(m, below, ref, false, false, 3000), 0);
  CHECK_EQ(m.run(), 0);
  // Above the target, supply is away from it.
  CHECK_EQ(ticks_to_trip(m, ref + 2e-3, ref, true, false, 3000), 0);
  // Supply on every other tick: the limit's ticks take twice as long.
  TrackingMonitor alt = cfg.tracking();
  int trip = 0;
  for (int k = 1; k <= 5000 && !trip; ++k)
    if (alt.tick(below, 4e5, ref, k % 2 == 1, false)) trip = k;
  CHECK_EQ(trip, 2 * 1153 + 1);
  // Within the band (1 mm) the run ends; back off it a new count starts.
  TrackingMonitor band = cfg.tracking();
  CHECK_EQ(ticks_to_trip(band, below, ref, true, false, 1000), 0);
  CHECK_EQ(band.run(), 1000);
  CHECK(!band.tick(ref - 0.999e-3, 4e5, ref, true, false));
  CHECK_EQ(band.run(), 0);
  CHECK_EQ(ticks_to_trip(band, below, ref, true, false, 2000), 1154);
  // Exactly error_band off is within it ("more than error_band" counts): 1 mm below a 2 mm
  // target (1e-3 - 2e-3 is -1e-3 exactly in doubles), supply on, never a count.
  TrackingMonitor at = cfg.tracking();
  CHECK_EQ(ticks_to_trip(at, 1e-3, 2e-3, true, false, 3000), 0);
  CHECK_EQ(at.run(), 0);
  // A position just off the band counts.
  TrackingMonitor edge = cfg.tracking();
  CHECK_EQ(ticks_to_trip(edge, ref - 1.0001e-3, ref, true, false, 2000), 1154);
}

TEST_CASE("tracking: a new target beyond the band, or the error on the other side, starts a new episode") {
  const Monitors cfg(1);
  TrackingMonitor m = cfg.tracking();
  CHECK_EQ(ticks_to_trip(m, 8e-3, 12e-3, true, false, 1100), 0);
  // The target moved by 0.9 mm (within the band): the same episode, its count goes on.
  CHECK_EQ(ticks_to_trip(m, 8e-3, 11.1e-3, true, false, 100), 1154 - 1100);
  TrackingMonitor n = cfg.tracking();
  CHECK_EQ(ticks_to_trip(n, 8e-3, 12e-3, true, false, 1100), 0);
  // Moved by 1.1 mm: a new episode with its own budget (10.9 mm: 1157 ticks on valveset I's supply).
  const int limit = std::max(n.limit_ticks(), n.exhaust_limit(10.9e-3));
  CHECK_EQ(ticks_to_trip(n, 8e-3, 10.9e-3, true, false, 3000), limit + 1);
  // The error on the other side (above the target now, exhaust towards it): a new episode.
  TrackingMonitor o = cfg.tracking();
  CHECK_EQ(ticks_to_trip(o, 8e-3, 12e-3, true, false, 1100), 0);
  CHECK_EQ(ticks_to_trip(o, 14e-3, 12e-3, false, true, 3000), 1154);
  // reset() (the supervisor's, on a new enable) forgets the episode.
  TrackingMonitor p = cfg.tracking();
  CHECK_EQ(ticks_to_trip(p, 8e-3, 12e-3, true, false, 1100), 0);
  p.reset();
  CHECK_EQ(ticks_to_trip(p, 8e-3, 12e-3, true, false, 3000), 1154);
}

TEST_CASE("tracking: off with either switch, and a reading or target that is not a number is no evidence") {
  for (int which = 0; which < 2; ++which) {
    Monitors cfg(1);
    (which ? cfg.r.enabled : cfg.t.enabled) = false;
    TrackingMonitor m = cfg.tracking();
    CHECK_EQ(ticks_to_trip(m, 8e-3, 12e-3, true, false, 5000), 0);
    CHECK_EQ(creep_trip(m, cfg, 10e-3, -5e-3, 12e-3, 2000), 0);
  }
  TrackingMonitor m = Monitors(1).tracking();
  CHECK_EQ(ticks_to_trip(m, 8e-3, 12e-3, true, false, 1000), 0);
  CHECK_EQ(ticks_to_trip(m, std::nan(""), 12e-3, true, false, 1000), 0);
  CHECK_EQ(ticks_to_trip(m, 8e-3, std::nan(""), true, false, 1000), 0);
  CHECK_EQ(ticks_to_trip(m, INFINITY, 12e-3, true, false, 1000), 0);
  CHECK_EQ(m.run(), 1000);  // the non-finite ticks did not count, nor end the episode
  CHECK_EQ(ticks_to_trip(m, 8e-3, 12e-3, true, false, 1000), 154);
}

TEST_CASE("creep: a piston moving away from its target trips after five parts and creep_confirm, whatever the valves") {
  // Defaults: creep_rate 0.5 mm/s, creep_window 0.4 s (parts of 100 ms), creep_confirm 20 ms.
  // 12 mm target, the piston 1.5 mm below it and sinking, the pressure reading holding its load.
  const Monitors cfg(1);
  // 1.7 mm/s (issue 22's pressure ramp on the truck): 170 um a 100 ms part, above 50 um.
  // Creeping from the tick the episode is older than five parts (501), confirmed 20 ticks later:
  // tick 521.
  TrackingMonitor m = cfg.tracking();
  CHECK_EQ(creep_trip(m, cfg, 10.5e-3, -1.7e-3, 12e-3, 3000), 521);
  CHECK(m.creep_tripped());
  // creep_tripped() names the latest trip's rule: a stroke-limit trip after a creep trip is not the creep's.
  m.reset();
  CHECK_EQ(ticks_to_trip(m, 10.5e-3, 12e-3, true, false, 3000), 1154);
  CHECK(!m.creep_tripped());
  // 3 mm/s: one scale of parts for every rate (the 50 ms one at 4x the rate tripped controller
  // I's limit cycle in the hour run, docs/SAFETY.md): the same tick 521.
  TrackingMonitor fast = cfg.tracking();
  CHECK_EQ(creep_trip(fast, cfg, 10.5e-3, -3e-3, 12e-3, 3000), 521);
  CHECK(fast.last_rule() == TrackingMonitor::Rule::Creep);
  // Above the target and rising: the same.
  TrackingMonitor up = cfg.tracking();
  CHECK_EQ(creep_trip(up, cfg, 13.5e-3, 1.7e-3, 12e-3, 3000), 521);
  // Slower than creep_rate (0.45 mm/s: 45 um a part): never, within 3 s (valves closed: no stroke count).
  TrackingMonitor slow = cfg.tracking();
  CHECK_EQ(creep_trip(slow, cfg, 10.5e-3, -0.45e-3, 12e-3, 3000), 0);
  CHECK(slow.max_creep_ratio() > 0.8 && slow.max_creep_ratio() < 1.0);
  // Moving towards the target (and still off it): no creep.
  TrackingMonitor back = cfg.tracking();
  CHECK_EQ(creep_trip(back, cfg, 6e-3, 1.7e-3, 12e-3, 3000), 0);
  CHECK(back.max_creep_ratio() == 0.0);
  // Within the band, moving away: no creep (1.5 mm/s from the target, 0.6 s to leave the band).
  TrackingMonitor near = cfg.tracking();
  CHECK_EQ(creep_trip(near, cfg, 12e-3, -1.5e-3, 12e-3, 600), 0);
  CHECK_EQ(near.creep_ticks(), 0);
}

TEST_CASE("creep: an oscillation shorter than a part, or one jump, is no creep") {
  const Monitors cfg(1);
  // A 2 mm peak-to-peak square wave of 20 ms period around 10 mm (2 mm below a 12 mm target).
  TrackingMonitor osc = cfg.tracking();
  int trip = 0;
  for (int k = 1; k <= 3000 && !trip; ++k)
    if (osc.tick(10e-3 + ((k / 10) % 2 ? 0.4e-3 : -0.4e-3), 4e5, 12e-3, false, false)) trip = k;
  CHECK_EQ(trip, 0);
  // One jump of 1 mm away, then still: moves one or two parts' means, never four steps in a row.
  TrackingMonitor jump = cfg.tracking();
  trip = 0;
  for (int k = 1; k <= 3000 && !trip; ++k)
    if (jump.tick(k < 700 ? 10.5e-3 : 9.5e-3, 4e5, 12e-3, false, false)) trip = k;
  CHECK_EQ(trip, 0);
}

TEST_CASE("creep: the parts scale with creep_window and the confirmation with creep_confirm") {
  Monitors cfg(1);
  cfg.t.creep_window = 0.8;   // parts of 200 ms
  cfg.t.creep_confirm = 0.05;
  TrackingMonitor m = cfg.tracking();
  CHECK_EQ(creep_trip(m, cfg, 10.5e-3, -1.7e-3, 12e-3, 3000), 1000 + 51);
  cfg.t.creep_rate = 2e-3;    // 1.7 mm/s is below it now
  TrackingMonitor slow = cfg.tracking();
  CHECK_EQ(creep_trip(slow, cfg, 10.5e-3, -1.7e-3, 12e-3, 3000), 0);
}

TEST_CASE("force creep: a slide away whose readings' force balance grows against it trips within its window") {
  // Defaults: force_window 0.125 s (five parts of 25 ms), force_rate 2 mm/s, force_band 100 N,
  // creep_confirm 20 ms. The piston 1.5 mm below a 12 mm target, sinking at 3 mm/s.
  const Monitors cfg(1);
  // The reading ramps +1 bar/s on top of the load's pressure: the upward force grows against the
  // sinking motion by A x 1 bar/s x 4 parts = 123 N over the parts, above 100 N + the load
  // tolerance's share of the load's change: the force creep trips long before the creep rule's
  // tick 521 (judged from the tick the episode is older than five parts + the velocity's ticks).
  TrackingMonitor up = cfg.tracking();
  const int t_up = creep_trip(up, cfg, 10.5e-3, -3e-3, 12e-3, 3000, 1e5);
  CHECK(t_up > 5 * 25 + kVel + 1 + 20 && t_up < 200);
  CHECK(up.last_rule() == TrackingMonitor::Rule::Force && up.creep_tripped());
  CHECK(up.max_force_ratio() > 1.0);
  // The reading falling instead: the balance moves with the motion, no force creep; the creep
  // rule trips at its own tick.
  TrackingMonitor down = cfg.tracking();
  CHECK_EQ(creep_trip(down, cfg, 10.5e-3, -3e-3, 12e-3, 3000, -1e5), 521);
  CHECK(down.last_rule() == TrackingMonitor::Rule::Creep);
  // A true reading (the load's pressure all along): no force creep either.
  TrackingMonitor held = cfg.tracking();
  CHECK_EQ(creep_trip(held, cfg, 10.5e-3, -3e-3, 12e-3, 3000), 521);
  CHECK(held.max_force_ratio() < 0.5);
  // Slower than force_rate (1.7 mm/s): the force creep does not judge, whatever the reading.
  TrackingMonitor slow = cfg.tracking();
  CHECK_EQ(creep_trip(slow, cfg, 10.5e-3, -1.7e-3, 12e-3, 3000, 1e5), 521);
  CHECK(slow.last_rule() == TrackingMonitor::Rule::Creep && slow.max_force_ratio() == 0.0);
  // force_window 0 switches the rule off.
  Monitors off(1);
  off.t.force_window = 0.0;
  TrackingMonitor none = off.tracking();
  CHECK_EQ(creep_trip(none, off, 10.5e-3, -3e-3, 12e-3, 3000, 1e5), 521);
  CHECK(none.last_rule() == TrackingMonitor::Rule::Creep);
}

TEST_CASE("slow drift: p V(x1) changing with the valves closed trips at threshold_bands readings' bands") {
  Monitors cfg(1);
  const DriftParams d;
  DriftMonitor m(d, cfg.r, cfg.c);
  const ActuatorModel& am = cfg.c.model;
  const double x1 = 5e-3, p0 = 4e5;
  // The valves closed for longer than the closing pipeline: the segment starts.
  for (int k = 0; k <= cfg.r.close_pipeline_ticks + 1; ++k) {
    m.on_command(false, false);
    CHECK(!m.tick(true, x1, p0));
  }
  // A pressure drift of dp per sample: the CUSUM grows by V dp a sample and trips on the first
  // sample where it exceeds 2 x (V p_band + p A x1_band), the band at that sample's p.
  const double dp = 20.0;
  int expect = 0;
  for (int k = 1; !expect; ++k)
    if (k * am.V(x1) * dp > 2.0 * (am.V(x1) * cfg.r.p_band + (p0 + dp * k) * am.A * cfg.r.x1_band)) expect = k;
  CHECK(expect > 300 && expect < 400);
  int trip = 0;
  for (int k = 1; k <= 100000 && !trip; ++k) {
    m.on_command(false, false);
    if (m.tick(true, x1, p0 + dp * k)) trip = k;
  }
  CHECK_EQ(trip, expect);
  CHECK(m.max_ratio() > 1.0);
  // A valve command ends the segment: the CUSUM starts again after the pipeline.
  DriftMonitor r(d, cfg.r, cfg.c);
  trip = 0;
  for (int k = 1; k <= 3 * expect && !trip; ++k) {
    const bool open = k % (expect / 2) == 0;
    r.on_command(open, false);
    if (r.tick(true, x1, p0 + dp * k)) trip = k;
  }
  CHECK_EQ(trip, 0);
  // Stale samples do not move it; the monitor off never trips.
  DriftParams off = d;
  off.enabled = false;
  DriftMonitor o(off, cfg.r, cfg.c);
  for (int k = 1; k <= 3 * expect; ++k) {
    o.on_command(false, false);
    CHECK(!o.tick(true, x1, p0 + dp * k));
  }
}
TEST_MAIN()
