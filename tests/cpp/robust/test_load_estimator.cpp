// IV's load estimate (controller/robust/load_estimator.hpp): the rest estimators (the stack of
// eq (IV.10), IV's default, and the RLS of eq (IV.4)) with their projection, the path
// correction, the air targets built on them.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "check.hpp"
#include "controller/robust/load_estimator.hpp"

using namespace clutchctl;

namespace {
const ActuatorModel kM = valveset_model(1);
// The pressure at rest at x1 of a clutch `c` approached in direction d with friction Fc,
// eq (IV.3) solved for p.
double p_rest(const ActuatorModel& c, double x1, int d, double Fc) { return c.P0 + (c.fl(x1) + d * Fc) / c.A; }
// The RLS of eq (IV.4) (rest_stack 0) and the stack of eq (IV.10) with n rests.
RobustParams rls() {
  RobustParams p;
  p.rest_stack = 0;
  return p;
}
RobustParams stack(int n = RobustParams::kMaxStack) {
  RobustParams p;
  p.rest_stack = n;
  return p;
}
// The largest change of fl over 3-7 mm against fl at those positions before.
double moved(const LoadEstimator& e, const double (&before)[3]) {
  double m = 0.0;
  const double xs[3] = {3e-3, 5e-3, 7e-3};
  for (int i = 0; i < 3; ++i) m = std::max(m, std::fabs(e.fl_hat(xs[i]) - before[i]));
  return m;
}
}  // namespace

TEST_CASE("the default rest estimator is the RLS of eq (IV.4); the stack holds up to 32 rests") {
  CHECK(RobustParams{}.rest_stack == 0);
  CHECK(RobustParams::kMaxStack == 32);
}

TEST_CASE("from reset: the preset, its prior, and the preset's own equilibrium air") {
  const LoadEstimator est(kM, RobustParams{});
  const LoadEstimate L = est.load(5e-3);
  CHECK(L.Kl == kM.Kl && L.Ml == kM.Ml && L.Ll == kM.Ll && L.Fc == 0.0 && L.updates == 0);
  CHECK(L.p_std > 0.0);
  for (double x : {1e-3, 5e-3, 12e-3}) {
    CHECK(est.x3_target(x, +1) == kM.x3_star(x));
    CHECK(est.x3_target(x, -1) == kM.x3_star(x));
    CHECK(est.fl_hat(x) == kM.fl(x));
  }
  CHECK(est.slope(20e-3, 1) >= 0.3 * kM.A * kM.P0);  // never planned as if the load were free
}

TEST_CASE("rests of a clutch 20 % off in Kl and Ll bring the equilibrium within 2 %, and narrow the std") {
  ActuatorModel c = kM;
  c.Kl *= 1.2;
  c.Ll *= 0.8;
  for (const RobustParams& rp : {stack(), rls()}) {
  LoadEstimator est(kM, rp);
  const double std0 = est.load(5e-3).p_std;
  for (int k = 0; k < 40; ++k) {
    const double x = 1e-3 + 1e-3 * (k % 10);
    est.rest(x, p_rest(c, x, +1, 0.0), +1, 30.0);
  }
  const LoadEstimate L = est.load(5e-3);
  CHECK(L.updates == 40);
  CHECK(L.p_std < std0);
  for (double x : {3e-3, 5e-3, 7e-3}) {
    const double p_hat = kM.P0 + est.fl_hat(x) / kM.A, p_true = p_rest(c, x, +1, 0.0);
    CHECK_CLOSE(p_hat - kM.P0, p_true - kM.P0, 0.02, 0.0);
  }
  }
}

TEST_CASE("friction: rests from above and below tell the band apart") {
  for (const RobustParams& rp : {stack(), rls()}) {
    LoadEstimator est(kM, rp);
    for (int k = 0; k < 60; ++k) {
      const double x = 2e-3 + 1e-3 * (k % 7);
      const int d = (k / 7) % 2 ? -1 : 1;
      est.rest(x, p_rest(kM, x, d, 150.0), d, 30.0);
    }
    CHECK_CLOSE(est.friction(), 150.0, 0.05, 0.0);
    CHECK(est.x3_target(5e-3, +1) > est.x3_target(5e-3, -1));
    RobustParams off = rp;
    off.friction = false;  // no friction column: its estimate stays 0
    LoadEstimator nf(kM, off);
    nf.rest(5e-3, p_rest(kM, 5e-3, 1, 150.0), 1, 30.0);
    CHECK(nf.friction() == 0.0 && nf.friction_var() == 0.0);
  }
}

TEST_CASE("projection: an absurd rest leaves the estimate inside load_range") {
  for (const RobustParams& rp : {stack(), rls()}) {
    const LoadRange r = load_range(kM, rp);
    LoadEstimator est(kM, rp);
    for (int k = 0; k < 20; ++k) est.rest(4e-3, 14e5, k % 2 ? 1 : -1, 30.0);
    const LoadEstimate L = est.load(4e-3);
    CHECK(L.Kl >= r.lo.Kl && L.Kl <= r.hi.Kl);
    CHECK(L.Ml >= r.lo.Ml && L.Ml <= r.hi.Ml);
    CHECK(L.Ll >= r.lo.Ll && L.Ll <= r.hi.Ll);
    CHECK(L.Fc >= r.lo.Fc && L.Fc <= r.hi.Fc);
  }
}

TEST_CASE("a rest on the estimate's own balance moves nothing but its confidence") {
  for (const RobustParams& rp : {stack(), rls()}) {
    LoadEstimator est(kM, rp);
    const double std0 = est.load(5e-3).p_std;
    est.rest(5e-3, p_rest(kM, 5e-3, 1, 0.0), 1, 30.0);
    const LoadEstimate L = est.load(5e-3);
    CHECK_CLOSE(L.Kl, kM.Kl, 1e-9, 0.0);
    CHECK_CLOSE(L.Ml, kM.Ml, 1e-9, 0.0);
    CHECK_CLOSE(L.Ll, kM.Ll, 1e-9, 0.0);
    CHECK(L.p_std < std0 && L.updates == 1);
  }
}

TEST_CASE("set_load: clamped into load_range, a non-finite value keeps the estimate's") {
  const RobustParams rp;
  const LoadRange r = load_range(kM, rp);
  LoadEstimator est(kM, rp);
  LoadEstimate s;
  s.Kl = 1e9;
  s.Ml = std::nan("");
  s.Ll = 600.0;
  s.Fc = -5.0;
  s.updates = 7;
  est.set_load(s);
  const LoadEstimate L = est.load(0.0);
  CHECK(L.Kl == r.hi.Kl && L.Ml == kM.Ml && L.Ll == 600.0 && L.Fc == 0.0 && L.updates == 7);
}

TEST_CASE("the path correction: a heavier load along an upward move raises that direction's air only, until the path ends") {
  LoadEstimator est(kM, RobustParams{});
  const double up0 = est.x3_target(6e-3, +1), down0 = est.x3_target(6e-3, -1);
  // Sliding up at 0.1 m/s, no acceleration, through a load 150 N heavier than the estimate.
  for (int k = 0; k < 20; ++k) {
    const double x = 3e-3 + 0.2e-3 * k, v = 0.1;
    const double p = kM.P0 + (kM.fl(x) + 150.0 + kM.D * v) / kM.A;
    est.path_sample(x, p, v, 0.0);
  }
  CHECK(est.x3_target(6e-3, +1) > up0 + 0.5 * 150.0 * kM.V(6e-3) / kM.A);
  CHECK(est.x3_target(6e-3, -1) == down0);
  CHECK(est.load(6e-3).Kl == kM.Kl);  // not into the rest estimate
  est.path_end();
  CHECK(est.x3_target(6e-3, +1) == up0);
}

TEST_MAIN()

TEST_CASE("the stack, eq (IV.10): a rest that adds no information barely moves it") {
  // Rests of a clutch 20 % off in Kl and Ll at 3-7 mm, from both sides, then one rest at a new
  // position (2.5 mm) 150 N off its balance (a rest inside the stick band, a bad pressure
  // reading). Then the same rest nineteen times more: a repeat joins its rest in the stack and
  // adds no weight, so the estimate moves further only as the other rests fade; the RLS takes
  // each repeat as a new measurement.
  ActuatorModel c = kM;
  c.Kl *= 1.2;
  c.Ll *= 0.8;
  LoadEstimator a(kM, stack()), b(kM, rls());
  for (int k = 0; k < 30; ++k) {
    const double x = 3e-3 + 1e-3 * (k % 5);
    const int d = (k / 5) % 2 ? -1 : 1;
    a.rest(x, p_rest(c, x, d, 100.0), d, 30.0);
    b.rest(x, p_rest(c, x, d, 100.0), d, 30.0);
  }
  CHECK(a.stack_size() == 10);  // 5 positions x 2 sides: the rest were repeats
  CHECK(b.stack_size() == 0);
  for (double x : {3e-3, 5e-3, 7e-3}) CHECK_CLOSE(a.fl_hat(x), c.fl(x), 0.01, 0.0);
  const double fa[3] = {a.fl_hat(3e-3), a.fl_hat(5e-3), a.fl_hat(7e-3)};
  const double fb[3] = {b.fl_hat(3e-3), b.fl_hat(5e-3), b.fl_hat(7e-3)};
  const double x_new = 2.5e-3, p_bad = p_rest(c, x_new, +1, 100.0) + 150.0 / kM.A;
  a.rest(x_new, p_bad, +1, 30.0);
  b.rest(x_new, p_bad, +1, 30.0);
  const double ma = moved(a, fa), mb = moved(b, fb);
  std::printf("  one bad rest at a new position moves fl over 3-7 mm by %.1f N (stack) vs %.1f N (RLS)\n", ma, mb);
  CHECK(ma < mb);
  for (int k = 0; k < 19; ++k) {
    a.rest(x_new, p_bad, +1, 30.0);
    b.rest(x_new, p_bad, +1, 30.0);
  }
  const double ma20 = moved(a, fa), mb20 = moved(b, fb);
  std::printf("  the same rest 20 times: %.1f N (stack) vs %.1f N (RLS)\n", ma20, mb20);
  CHECK(a.stack_size() == 11);
  CHECK(ma20 < ma + 10.0);   // only as the stack's other rests fade (forgetting^19)
  CHECK(ma20 < 0.5 * mb20);
  CHECK(mb20 > mb + 20.0);
  CHECK(a.load(5e-3).updates == 50);
}

TEST_CASE("the stack: the rests that ran the RLS's Ml onto its bound leave it near the clutch's") {
  // The 16 rests (position, side) of the tuning cell VS1 paper, Ll x0.75, seed 101, random 1002,
  // each exactly on the clutch's balance. The RLS, linearised in Ll once per rest, takes Ml
  // from 20 000 to its lower bound 0 (the 7.99 mm rest moves Ll past the clutch's 375 /m, the
  // 4.45 mm rest after it throws Ml to 600 N/m); the stack's fit, re-linearised at every rest,
  // stays near the clutch and inside load_range.
  const double xs[16] = {4.31, 3.85, 3.71, 7.99, 4.45, 3.03, 3.15, 4.01, 3.01, 3.14, 5.87, 4.45, 4.66, 8.21, 4.95, 9.19};
  const int ds[16] = {1, -1, -1, 1, -1, -1, 1, 1, -1, 1, 1, -1, 1, 1, -1, 1};
  ActuatorModel c = kM;
  c.Ll *= 0.75;
  LoadEstimator a(kM, stack()), b(kM, rls());
  const LoadRange r = load_range(kM, stack());
  double ml_min_a = kM.Ml, ml_min_b = kM.Ml;
  for (int k = 0; k < 16; ++k) {
    const double x = 1e-3 * xs[k];
    a.rest(x, p_rest(c, x, ds[k], 0.0), ds[k], 30.0);
    b.rest(x, p_rest(c, x, ds[k], 0.0), ds[k], 30.0);
    ml_min_a = std::min(ml_min_a, a.load(5e-3).Ml);
    ml_min_b = std::min(ml_min_b, b.load(5e-3).Ml);
    const LoadEstimate L = a.load(5e-3);
    CHECK(L.Kl > r.lo.Kl && L.Kl < r.hi.Kl && L.Ml > r.lo.Ml && L.Ml < r.hi.Ml && L.Ll > r.lo.Ll && L.Ll < r.hi.Ll);
  }
  std::printf("  least Ml on the way: stack %.0f, RLS %.0f N/m (the clutch's %.0f)\n", ml_min_a, ml_min_b, c.Ml);
  CHECK(ml_min_b == r.lo.Ml);  // what the stack replaces: the RLS on its bound
  CHECK(ml_min_a > 0.8 * c.Ml);
  CHECK_CLOSE(a.load(5e-3).Ll, c.Ll, 0.05, 0.0);
  for (double x : {3e-3, 5e-3, 7e-3}) CHECK_CLOSE(a.fl_hat(x), c.fl(x), 0.002, 0.0);
}

TEST_CASE("the stack: a rest keeps `forgetting` of its weight per new rest, and the lightest leaves") {
  // Four rests into a stack of 4: 3, 4 (after a stuck pulse: stuck_noise's weight), 5, 6 mm.
  RobustParams p = stack(4);
  const double lam = p.forgetting, w30 = 1.0 / (30.0 * 30.0), w75 = 1.0 / (75.0 * 75.0);
  LoadEstimator est(kM, p);
  const double x[4] = {3e-3, 4e-3, 5e-3, 6e-3}, sig[4] = {30.0, 75.0, 30.0, 30.0};
  for (int k = 0; k < 4; ++k) est.rest(x[k], p_rest(kM, x[k], 1, 0.0), 1, sig[k]);
  CHECK(est.stack_size() == 4);
  CHECK_CLOSE(est.stack_rest(0).w, w30 * lam * lam * lam, 1e-12, 0.0);
  CHECK_CLOSE(est.stack_rest(1).w, w75 * lam * lam, 1e-12, 0.0);
  CHECK_CLOSE(est.stack_rest(3).w, w30, 1e-12, 0.0);
  CHECK(est.stack_rest(0).age == 3 && est.stack_rest(3).age == 0);
  // A repeat of the 5 mm rest from the same side, 0.1 mm off: the stack ages, and the repeat
  // joins its rest (position and value their weighted means), whose weight is then the larger
  // of the two: the repeat's.
  est.rest(5.1e-3, p_rest(kM, 5.1e-3, 1, 0.0), 1, 30.0);
  CHECK(est.stack_size() == 4);
  CHECK_CLOSE(est.stack_rest(0).w, w30 * std::pow(lam, 4), 1e-12, 0.0);
  CHECK_CLOSE(est.stack_rest(2).w, w30, 1e-12, 0.0);
  CHECK_CLOSE(est.stack_rest(2).x1, (lam * lam * 5e-3 + 5.1e-3) / (lam * lam + 1.0), 1e-12, 0.0);
  CHECK(est.stack_rest(2).age == 0 && est.stack_rest(0).age == 4);
  // The same position approached from the other side is another balance: a new rest. The
  // stack is full: the stuck rest leaves (lighter than the older 3 mm one), not the oldest.
  est.rest(5e-3, p_rest(kM, 5e-3, -1, 0.0), -1, 30.0);
  CHECK(est.stack_size() == 4);
  CHECK(est.stack_rest(1).x1 == 5e-3 && est.stack_rest(1).fc == -1.0 && est.stack_rest(1).w == w30);
  CHECK(est.stack_rest(0).x1 == 3e-3);
  // Then a new rest again: now the oldest, lightest one (3 mm) leaves.
  est.rest(7e-3, p_rest(kM, 7e-3, 1, 0.0), 1, 30.0);
  CHECK(est.stack_rest(0).x1 == 7e-3);
  // Without forgetting every rest keeps its weight, and of equally light ones the oldest leaves.
  p.forgetting = 1.0;
  LoadEstimator nf(kM, p);
  for (int k = 0; k < 6; ++k) nf.rest(1e-3 * (3 + k), p_rest(kM, 1e-3 * (3 + k), 1, 0.0), 1, 30.0);
  CHECK(nf.stack_rest(0).x1 == 7e-3 && nf.stack_rest(1).x1 == 8e-3 && nf.stack_rest(2).x1 == 5e-3);
  CHECK(nf.stack_rest(0).w == w30 && nf.stack_rest(2).w == w30);
}

TEST_CASE("the stack follows a clutch that changes: its old rests fade and leave") {
  // 40 rests of the preset's clutch at 3-7 mm, both sides, then 80 of a worn one (Kl -25 %, Ll
  // +15 %) over the same range, 0.25 mm apart: the old rests are repeated (a repeat joins its
  // rest, weighted by age) or, the stack full, leave as the lightest. At the end fl over
  // 3-7 mm is within 0.5 % of the worn clutch's, Kl and Ll within 5 %, the weakly determined Ml
  // within 15 % (measured: 11 %). (A rest at a position
  // never visited again only fades, by `forgetting` per rest: after a step change of the
  // clutch it pulls the fit until the stack is full.)
  ActuatorModel worn = kM;
  worn.Kl *= 0.75;
  worn.Ll *= 1.15;
  LoadEstimator est(kM, stack());
  for (int k = 0; k < 40; ++k) {
    const double x = 3e-3 + 1e-3 * (k % 5);
    const int d = (k / 5) % 2 ? -1 : 1;
    est.rest(x, p_rest(kM, x, d, 100.0), d, 30.0);
  }
  for (int k = 0; k < 80; ++k) {
    const double x = 3e-3 + 0.25e-3 * (k % 17);
    const int d = (k / 17) % 2 ? -1 : 1;
    est.rest(x, p_rest(worn, x, d, 100.0), d, 30.0);
  }
  CHECK(est.stack_size() == 32);
  for (double x : {3e-3, 5e-3, 7e-3}) CHECK_CLOSE(est.fl_hat(x), worn.fl(x), 0.005, 0.0);
  const LoadEstimate L = est.load(5e-3);
  CHECK_CLOSE(L.Kl, worn.Kl, 0.05, 0.0);
  CHECK_CLOSE(L.Ml, worn.Ml, 0.15, 0.0);
  CHECK_CLOSE(L.Ll, worn.Ll, 0.05, 0.0);
  CHECK_CLOSE(est.friction(), 100.0, 0.05, 0.0);
}

TEST_CASE("friction_init: the estimate and its prior start at a known Fc, inside the projection") {
  RobustParams p;
  p.friction_init = 150.0;
  LoadEstimator est(kM, p);
  CHECK(est.friction() == 150.0);
  // The air targets carry the band from the first move: above for up, below for down.
  CHECK(est.x3_target(5e-3, +1) > kM.x3_star(5e-3) && est.x3_target(5e-3, -1) < kM.x3_star(5e-3));
  // Rests of a clutch with that friction leave it there (the prior's mean is the start).
  for (int k = 0; k < 20; ++k) {
    const double x = 2e-3 + 1e-3 * (k % 7);
    const int d = (k / 7) % 2 ? -1 : 1;
    est.rest(x, p_rest(kM, x, d, 150.0), d, 30.0);
  }
  CHECK_CLOSE(est.friction(), 150.0, 0.02, 0.0);
  est.reset();
  CHECK(est.friction() == 150.0);  // a reset returns to the belief, not to 0
  p.friction_init = 10.0 * p.friction_max;
  CHECK(LoadEstimator(kM, p).friction() == p.friction_max);  // projected like any estimate
  p.friction = false;
  CHECK(LoadEstimator(kM, p).friction() == 0.0);  // without friction in the model, none
}
