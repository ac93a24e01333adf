// IV's fine pulse decision (controller/robust/pulse_planner.hpp) on valves of round numbers:
// a supply of 1 J and an exhaust of 0.5 J of air per period, no lags.
#include <cmath>

#include "check.hpp"
#include "controller/robust/pulse_planner.hpp"

using namespace clutchctl;

namespace {

PulseValve valve(double joule_per_period) { return PulseValve{1e-3, 0.0, 0.0, joule_per_period * 1e3}; }
const PulseValve kFwd = valve(1.0), kBack = valve(0.5), kNone = valve(0.0);

PulseAsk ask(double need, double tolJ) {
  PulseAsk q;
  q.need = need;
  q.tol_air = tolJ;
  q.reach = 1.0;
  q.error = 1e-3;  // well outside the tolerance: pairs allowed
  q.tol = 0.05e-3;
  return q;
}

PulsePlanner planner() { return PulsePlanner(RobustParams{}); }  // max_pulse 40, 6 fine pulses

}  // namespace

TEST_CASE("air(n): open time of n periods plus the lags, times the rate, never below 0") {
  const PulseValve v{1e-3, 2e-3, 1e-3, 100.0};
  CHECK(v.air(3) == (3e-3 + 1e-3 - 2e-3) * 100.0);
  CHECK(v.air(1) == 0.0);  // the opening lag eats the whole command
}

TEST_CASE("a single pulse is accepted within twice the air tolerance, not only within it") {
  // need 0.6 J: one period gives 1 J, residual 0.4 J. tolJ 0.25: 0.4 <= 2 tolJ, > tolJ.
  PulseAsk q = ask(0.6, 0.25);
  q.fine_count = 6;  // fine pulses used up: no pair, and a fallback pulse must halve the error
  const PulsePlan p = planner().decide(q, kFwd, kBack);
  CHECK(p.best == 1);
  CHECK(std::fabs(p.best_res - 0.4) < 1e-12);
  CHECK(p.first == 1);  // with tolJ alone this would hold (0.4 is not below 0.5 * 0.6)
  CHECK(!p.pair);
  // The same single pulse with pairs allowed is still taken as it is, not replaced by a pair
  // (a pair 1 J up, 0.5 J back lands within tolJ here and would win at tolJ).
  q.fine_count = 0;
  const PulsePlan p2 = planner().decide(q, kFwd, kBack);
  CHECK(p2.first == 1);
  CHECK(!p2.pair);
}

TEST_CASE("just beyond twice the tolerance the single pulse is refused") {
  PulseAsk q = ask(0.6, 0.19);  // 0.4 > 2 * 0.19
  q.fine_count = 6;
  const PulsePlan p = planner().decide(q, kFwd, kBack);
  CHECK(p.best == 1);
  CHECK(p.first == 0);  // and it does not halve the error: hold
  q.fine_count = 0;     // pulses left: the pair (1 J up, 0.5 J back: net 0.5, residual 0.1)
  const PulsePlan p2 = planner().decide(q, kFwd, kBack);
  CHECK(p2.first == 1);
  CHECK(p2.pair);
}

TEST_CASE("below the smallest pulse: the first pulse of a pair whose net air fits") {
  // need 0.3 J: one period overshoots by 0.7 J; one exhaust period back (0.5 J) leaves 0.2 J.
  const PulsePlan p = planner().decide(ask(0.3, 0.25), kFwd, kBack);
  CHECK(p.best == 0);  // no single pulse improves on holding
  CHECK(p.first == 1);
  CHECK(p.pair);
}

TEST_CASE("no pair: after a pair's first pulse, without a back valve, near the tolerance, too far past") {
  PulseAsk q = ask(0.3, 0.25);
  q.pair_pending = true;  // no ping-pong between two rests that each look like a first half
  CHECK(planner().decide(q, kFwd, kBack).first == 0);
  CHECK(planner().decide(ask(0.3, 0.25), kFwd, kNone).first == 0);
  q = ask(0.3, 0.25);
  q.error = 2.0 * q.tol;  // not well outside the tolerance
  CHECK(planner().decide(q, kFwd, kBack).first == 0);
  q = ask(0.3, 0.25);
  q.reach = 0.5;  // the first pulse would go 0.7 J past
  CHECK(planner().decide(q, kFwd, kBack).first == 0);
  q = ask(0.3, 0.25);
  q.fine_count = 6;
  CHECK(planner().decide(q, kFwd, kBack).first == 0);
}

TEST_CASE("no pair fits the tolerance: the nearest one if it more than halves the error") {
  // need 0.45 J: 1 J up, 0.5 J back leaves 0.05 J, outside tolJ 0.01 but below 0.5 * 0.45.
  const PulsePlan p = planner().decide(ask(0.45, 0.01), kFwd, kBack);
  CHECK(p.first == 1);
  CHECK(p.pair);
  RobustParams rp;
  rp.pair_gain = 0.0;  // off
  CHECK(PulsePlanner(rp).decide(ask(0.45, 0.01), kFwd, kBack).first == 0);
  PulseAsk q = ask(0.45, 0.01);
  q.fine_count = 5;  // a pair needs two of the fine pulses left
  CHECK(planner().decide(q, kFwd, kBack).first == 0);
}

TEST_CASE("a single pulse outside the tolerance must improve on holding: by a fifth, by half when used up") {
  // need 2.6 J: 3 periods leave 0.4 J (tolJ 0.1: outside); 0.4 < 0.8 * 2.6 and < 0.5 * 2.6.
  PulseAsk q = ask(2.6, 0.1);
  q.error = 1.5 * q.tol;  // no pair
  CHECK(planner().decide(q, kFwd, kBack).first == 3);
  // need 0.7 J: 1 period leaves 0.3 J, below 0.8 * 0.7.
  q.need = 0.7;
  CHECK(planner().decide(q, kFwd, kBack).first == 1);
  q.need = 0.55;  // 0.45 left, not below 0.8 * 0.55: hold even with pulses left
  CHECK(planner().decide(q, kFwd, kBack).first == 0);
  q.need = 0.6;  // 0.4 left: < 0.48 with pulses left, not < 0.3 once used up
  CHECK(planner().decide(q, kFwd, kBack).first == 1);
  q.fine_count = 6;
  CHECK(planner().decide(q, kFwd, kBack).first == 0);
}

TEST_CASE("the longest pulse is max_pulse periods") {
  RobustParams rp;
  rp.max_pulse = 5;
  PulseAsk q = ask(20.0, 0.1);
  q.error = 1.5 * q.tol;
  const PulsePlan p = PulsePlanner(rp).decide(q, kFwd, kBack);
  CHECK(p.best == 5);
  CHECK(p.first == 5);  // 15 J left of 20: improves by more than a fifth
}

TEST_MAIN()
