// IV's velocity fit (controller/robust/savitzky_golay.hpp): a cubic fit is exact on a cubic.
#include <cmath>

#include "check.hpp"
#include "controller/robust/savitzky_golay.hpp"

using namespace clutchctl;

namespace {
constexpr int K = 32;
constexpr double T = 1e-3;
// x(t) = c0 + c1 t + c2 t^2 + c3 t^3, t in s.
constexpr double c0 = 5e-3, c1 = 0.08, c2 = -3.0, c3 = 200.0;
double cubic(double t) { return c0 + t * (c1 + t * (c2 + t * c3)); }
}  // namespace

TEST_CASE("velocity and acceleration of a cubic at the window's centre, for every half width") {
  for (int h = 2; 2 * h + 1 <= K; ++h) {
    const SavitzkyGolay<K> sg(h);
    CHECK(sg.half() == h && sg.span() == 2 * h + 1);
    SampleWindow<K> w;
    const int n = 2 * h + 1 + 3;  // a few older samples the fit must not read
    for (int k = 0; k < n; ++k) w.push(cubic(k * T), 1e5 + k);
    const SavitzkyGolay<K>::Fit f = sg.fit(w, T);
    const double tc = (n - 1 - h) * T;  // h samples back from the newest
    CHECK_CLOSE(f.v, c1 + 2 * c2 * tc + 3 * c3 * tc * tc, 1e-6, 1e-9);
    CHECK_CLOSE(f.a, 2 * c2 + 6 * c3 * tc, 1e-5, 1e-6);
    CHECK(f.x1 == w.x1(h) && f.p == w.p(h));
    double lo = w.x1(0), hi = lo;
    for (int j = 0; j <= 2 * h; ++j) {
      lo = std::min(lo, w.x1(j));
      hi = std::max(hi, w.x1(j));
    }
    CHECK(f.x1_min == lo && f.x1_max == hi);
  }
}

TEST_CASE("a piston at rest has no velocity and no acceleration") {
  const SavitzkyGolay<K> sg(4);
  SampleWindow<K> w;
  for (int k = 0; k < 9; ++k) w.push(7e-3, 2e5);
  const SavitzkyGolay<K>::Fit f = sg.fit(w, T);
  CHECK(f.v == 0.0 && f.a == 0.0);
}

TEST_MAIN()
