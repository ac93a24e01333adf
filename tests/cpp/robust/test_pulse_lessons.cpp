// What IV learns from a fine pulse's two rests (controller/robust/pulse_lessons.hpp): a stuck
// piston, and the measured air per position that sizes the next pulse once one missed.
#include "check.hpp"
#include "controller/robust/pulse_lessons.hpp"

using namespace clutchctl;

namespace {
const ActuatorModel kM = valveset_model(1);
constexpr double kNearZero = 0.2e-3;
}  // namespace

TEST_CASE("air in, hardly any motion, off the stops: the piston sticks, and no slope is measured") {
  const LoadEstimator est(kM, RobustParams{});
  PulseLessons l(kM, RobustParams{}, kNearZero);
  CHECK(!l.stuck());
  const double S = est.slope(5e-3, 1), dx3 = 2.0;
  l.learn(5e-3, 5e-3 + 0.2 * dx3 / S, dx3, 2.0, +1, est, 6e-3, false);  // moved a fifth of the air's way
  CHECK(l.stuck());
  CHECK(l.slope(5e-3, S) == S);
  // On the rest stop a piston that does not move is held by the stop, not stuck.
  PulseLessons at_stop(kM, RobustParams{}, kNearZero);
  at_stop.learn(0.1e-3, 0.1e-3, dx3, 2.0, +1, est, 6e-3, false);
  CHECK(!at_stop.stuck());
  l.reset();
  CHECK(!l.stuck());
}

TEST_CASE("a pulse that made the error worse: the next ones to this target are sized by the measured slope") {
  const LoadEstimator est(kM, RobustParams{});
  PulseLessons l(kM, RobustParams{}, kNearZero);
  const double S = est.slope(5e-3, 1);
  // From 5.00 to 5.20 mm for a target at 5.05 mm: worse, with 1.5 S of air per metre.
  const double dx = 0.2e-3, dx3 = 1.5 * S * dx;
  l.learn(5e-3, 5e-3 + dx, dx3, dx3, +1, est, 5.05e-3, false);
  CHECK(!l.stuck());
  CHECK_CLOSE(l.slope(5.1e-3, S), dx3 / dx, 1e-9, 0.0);  // dx3 over the rests' own difference
  CHECK(l.slope(5.1e-3 + 0.6e-3, S) == S);  // beyond sec_reach of the pulse's midpoint
  const double S_low = 0.4 * S;
  CHECK(l.slope(5.1e-3, S_low) == 3.0 * S_low);  // within 3x of the estimate's
  l.new_target();
  CHECK(l.slope(5.1e-3, S) == S);
}

TEST_CASE("no measured slope: a better pulse, a pair's first pulse, a small move, a sure friction") {
  const LoadEstimator est(kM, RobustParams{});
  const double S = est.slope(5e-3, 1), dx = 0.2e-3, dx3 = 1.5 * S * dx;
  PulseLessons better(kM, RobustParams{}, kNearZero);
  better.learn(5e-3, 5e-3 + dx, dx3, dx3, +1, est, 5.3e-3, false);  // nearer its target
  CHECK(better.slope(5.1e-3, S) == S);
  PulseLessons pair(kM, RobustParams{}, kNearZero);
  pair.learn(5e-3, 5e-3 + dx, dx3, dx3, +1, est, 5.05e-3, true);
  CHECK(pair.slope(5.1e-3, S) == S);
  PulseLessons small(kM, RobustParams{}, kNearZero);
  small.learn(5e-3, 5e-3 + 50e-6, 1.5 * S * 50e-6, 1.5 * S * 50e-6, +1, est, 5.01e-3, false);  // < 2 rest_band_x
  CHECK(small.slope(5.02e-3, S) == S);
  LoadEstimator sticky(kM, RobustParams{});
  LoadEstimate L = sticky.load(5e-3);
  L.Fc = 50.0;
  sticky.set_load(L);
  PulseLessons f(kM, RobustParams{}, kNearZero);
  f.learn(5e-3, 5e-3 + dx, dx3, dx3, +1, sticky, 5.05e-3, false);
  CHECK(f.slope(5.1e-3, S) == S);
}

TEST_MAIN()
