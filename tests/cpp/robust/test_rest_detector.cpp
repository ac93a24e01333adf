// IV's sample window and rest test (controller/robust/sample_window.hpp, rest_detector.hpp).
#include <cmath>

#include "check.hpp"
#include "controller/robust/rest_detector.hpp"
#include "controller/robust/sample_window.hpp"

using namespace clutchctl;

namespace {
constexpr int K = RobustParams::kMaxWindow;

// n samples x1(k), p(k) for k = 0 (oldest) .. n - 1 (newest).
template <class X, class P>
SampleWindow<K> window(int n, X x1, P p) {
  SampleWindow<K> w;
  for (int k = 0; k < n; ++k) w.push(x1(k), p(k));
  return w;
}
}  // namespace

TEST_CASE("sample window: newest first, wraps around, restart forgets the samples") {
  SampleWindow<4> w;
  CHECK(w.size() == 0);
  for (int k = 0; k < 6; ++k) w.push(double(k), 10.0 * k);
  CHECK(w.size() == 4);
  CHECK(w.x1(0) == 5.0 && w.x1(3) == 2.0);
  CHECK(w.p(0) == 50.0 && w.p(3) == 20.0);
  w.restart();
  CHECK(w.size() == 0);
  w.push(7.0, 70.0);
  CHECK(w.size() == 1 && w.x1(0) == 7.0);
}

TEST_CASE("a still window is a rest, at its means") {
  const RobustParams rp;  // 10 samples, 30 um, 3000 Pa, curvature 8 um
  const RestDetector rd(rp);
  const SampleWindow<K> w = window(12, [](int k) { return 5e-3 + 1e-6 * (k % 2); },
                                   [](int k) { return 3e5 + 100.0 * (k % 3); });
  double xa = 0.0, pa = 0.0;
  CHECK(rd.still(w, xa, pa));
  double sx = 0.0, sp = 0.0;
  for (int j = 0; j < 10; ++j) {
    sx += w.x1(j);
    sp += w.p(j);
  }
  CHECK(xa == sx / 10 && pa == sp / 10);
}

TEST_CASE("not a rest: too few samples, a spread in position or in pressure") {
  RobustParams rp;
  rp.rest_curve = 0.0;  // the spreads alone (a single outlier also bends the window)
  const RestDetector rd(rp);
  double xa = -1.0, pa = -1.0;
  const auto still_x = [](int) { return 5e-3; };
  const auto still_p = [](int) { return 3e5; };
  CHECK(!rd.still(window(9, still_x, still_p), xa, pa));
  CHECK(xa == -1.0 && pa == -1.0);  // untouched
  CHECK(!rd.still(window(10, [](int k) { return 5e-3 + (k == 4 ? 31e-6 : 0.0); }, still_p), xa, pa));
  CHECK(rd.still(window(10, [](int k) { return 5e-3 + (k == 4 ? 29e-6 : 0.0); }, still_p), xa, pa));
  CHECK(!rd.still(window(10, still_x, [](int k) { return 3e5 + (k == 4 ? 3000.0 : 0.0); }), xa, pa));
  // Only the newest n samples count.
  CHECK(rd.still(window(20, [](int k) { return k < 10 ? 1e-3 * k : 5e-3; }, still_p), xa, pa));
}

TEST_CASE("the turning point of a slow swing is no rest; a steady drift is") {
  const RobustParams rp;
  const RestDetector rd(rp);
  double xa = 0.0, pa = 0.0;
  const auto still_p = [](int) { return 3e5; };
  // A parabola 25 um deep over the window: within the band, ends 25 um above the middle.
  const auto swing = [](int k) { const double u = (k - 4.5) / 4.5; return 5e-3 + 25e-6 * u * u; };
  const SampleWindow<K> w = window(10, swing, still_p);
  CHECK(rd.turning(w));
  CHECK(!rd.still(w, xa, pa));
  RobustParams off = rp;
  off.rest_curve = 0.0;
  CHECK(RestDetector(off).still(w, xa, pa));
  // A drift of 2.5 um per sample (22.5 um over the window) scores no curvature.
  const SampleWindow<K> drift = window(10, [](int k) { return 5e-3 + 2.5e-6 * k; }, still_p);
  CHECK(!rd.turning(drift));
  CHECK(rd.still(drift, xa, pa));
  // Windows whose n - t is odd average the middle third's two centrings (n = 11: t = 3).
  RobustParams odd = rp;
  odd.rest_window = 11;
  CHECK(!RestDetector(odd).turning(window(11, [](int k) { return 5e-3 + 2.5e-6 * k; }, still_p)));
}

TEST_MAIN()
