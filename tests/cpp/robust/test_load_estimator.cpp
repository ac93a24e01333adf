// IV's load estimate (controller/robust/load_estimator.hpp): the static balance's RLS with its
// projection, the path correction, the air targets built on them.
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
}  // namespace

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
  LoadEstimator est(kM, RobustParams{});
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

TEST_CASE("friction: rests from above and below tell the band apart") {
  LoadEstimator est(kM, RobustParams{});
  for (int k = 0; k < 60; ++k) {
    const double x = 2e-3 + 1e-3 * (k % 7);
    const int d = (k / 7) % 2 ? -1 : 1;
    est.rest(x, p_rest(kM, x, d, 150.0), d, 30.0);
  }
  CHECK_CLOSE(est.friction(), 150.0, 0.05, 0.0);
  CHECK(est.x3_target(5e-3, +1) > est.x3_target(5e-3, -1));
  RobustParams off;
  off.friction = false;  // no friction column: its estimate stays 0
  LoadEstimator nf(kM, off);
  nf.rest(5e-3, p_rest(kM, 5e-3, 1, 150.0), 1, 30.0);
  CHECK(nf.friction() == 0.0 && nf.friction_var() == 0.0);
}

TEST_CASE("projection: an absurd rest leaves the estimate inside load_range") {
  const RobustParams rp;
  const LoadRange r = load_range(kM, rp);
  LoadEstimator est(kM, rp);
  for (int k = 0; k < 20; ++k) est.rest(4e-3, 14e5, k % 2 ? 1 : -1, 30.0);
  const LoadEstimate L = est.load(4e-3);
  CHECK(L.Kl >= r.lo.Kl && L.Kl <= r.hi.Kl);
  CHECK(L.Ml >= r.lo.Ml && L.Ml <= r.hi.Ml);
  CHECK(L.Ll >= r.lo.Ll && L.Ll <= r.hi.Ll);
  CHECK(L.Fc >= r.lo.Fc && L.Fc <= r.hi.Fc);
}

TEST_CASE("a rest on the estimate's own balance moves nothing but its confidence") {
  LoadEstimator est(kM, RobustParams{});
  const double std0 = est.load(5e-3).p_std;
  est.rest(5e-3, p_rest(kM, 5e-3, 1, 0.0), 1, 30.0);
  const LoadEstimate L = est.load(5e-3);
  CHECK_CLOSE(L.Kl, kM.Kl, 1e-9, 0.0);
  CHECK_CLOSE(L.Ll, kM.Ll, 1e-9, 0.0);
  CHECK(L.p_std < std0 && L.updates == 1);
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

TEST_CASE("concurrent learning, eq (IV.10): a rest that adds no information barely moves it") {
  // Rests of a clutch 20 % off in Kl and Ll at 3-7 mm, from both sides, then one rest at a new
  // position (2.5 mm) 150 N off its balance (a rest inside the stick band, a bad pressure
  // reading). The stack's rests hold the estimate where they put it; the RLS's forgetting has
  // left the older rests less weight, so the one rest moves it further. Then the same rest
  // twenty times: it replaces itself in the stack and moves it no further.
  ActuatorModel c = kM;
  c.Kl *= 1.2;
  c.Ll *= 0.8;
  RobustParams cl;
  cl.rest_stack = 6;
  LoadEstimator a(kM, cl), b(kM, RobustParams{});
  for (int k = 0; k < 30; ++k) {
    const double x = 3e-3 + 1e-3 * (k % 5);
    const int d = (k / 5) % 2 ? -1 : 1;
    a.rest(x, p_rest(c, x, d, 100.0), d, 30.0);
    b.rest(x, p_rest(c, x, d, 100.0), d, 30.0);
  }
  CHECK(a.stack_size() == 6);
  CHECK(b.stack_size() == 0);
  for (double x : {3e-3, 5e-3, 7e-3})
    CHECK_CLOSE(a.fl_hat(x), c.fl(x), 0.02, 5.0);
  auto moved = [&](const LoadEstimator& e, const double (&before)[3]) {
    double m = 0.0;
    const double xs[3] = {3e-3, 5e-3, 7e-3};
    for (int i = 0; i < 3; ++i) m = std::max(m, std::fabs(e.fl_hat(xs[i]) - before[i]));
    return m;
  };
  const double fa[3] = {a.fl_hat(3e-3), a.fl_hat(5e-3), a.fl_hat(7e-3)};
  const double fb[3] = {b.fl_hat(3e-3), b.fl_hat(5e-3), b.fl_hat(7e-3)};
  const double x_new = 2.5e-3, p_bad = p_rest(c, x_new, +1, 100.0) + 150.0 / kM.A;
  a.rest(x_new, p_bad, +1, 30.0);
  b.rest(x_new, p_bad, +1, 30.0);
  const double ma = moved(a, fa), mb = moved(b, fb);
  std::printf("  one bad rest at a new position moves fl over 3-7 mm by %.1f N (CL) vs %.1f N (RLS)\n", ma, mb);
  CHECK(ma < mb);
  // The same bad rest nineteen more times: no new information. In the stack it replaces itself;
  // the RLS takes each as a new measurement.
  for (int k = 0; k < 19; ++k) {
    a.rest(x_new, p_bad, +1, 30.0);
    b.rest(x_new, p_bad, +1, 30.0);
  }
  const double ma20 = moved(a, fa), mb20 = moved(b, fb);
  std::printf("  the same rest 20 times: %.1f N (CL) vs %.1f N (RLS)\n", ma20, mb20);
  CHECK(ma20 < ma + 1.0);
  CHECK(mb20 > mb + 20.0);  // measured: RLS 81 -> 121 N, CL 64 -> 64 N
  CHECK(a.load(5e-3).updates == 50);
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
