// IV's rest test on the sample window (docs/EQUATIONS.md, eq (IV.9)): the piston is at rest
// when position and pressure stayed within their bands over the last n samples and the window
// is not the turning point of a slow swing. Whether the valves are quiet is the valve model's
// to say (valve_air.hpp); the mode machine asks both. Pure, real-time safe.
#pragma once

#include <algorithm>
#include <cmath>

#include "controller/robust/params.hpp"
#include "controller/robust/sample_window.hpp"

namespace clutchctl {

class RestDetector {
 public:
  RestDetector() = default;
  explicit RestDetector(const RobustParams& p) noexcept
      : n_(p.rest_window), band_x_(p.rest_band_x), band_p_(p.rest_band_p), curve_(p.rest_curve) {}

  int window() const noexcept { return n_; }

  // True, with the window's mean position and pressure, if the newest n samples are a rest.
  template <int K>
  bool still(const SampleWindow<K>& w, double& x_avg, double& p_avg) const noexcept {
    const int n = n_;
    if (w.size() < n) return false;
    double xmin = w.x1(0), xmax = xmin, pmin = w.p(0), pmax = pmin, sx = 0.0, sp = 0.0;
    for (int j = 0; j < n; ++j) {
      const double x = w.x1(j), pp = w.p(j);
      xmin = std::min(xmin, x); xmax = std::max(xmax, x);
      pmin = std::min(pmin, pp); pmax = std::max(pmax, pp);
      sx += x;
      sp += pp;
    }
    if (xmax - xmin >= band_x_ || pmax - pmin >= band_p_) return false;
    if (turning(w)) return false;
    x_avg = sx / n;
    p_avg = sp / n;
    return true;
  }

  // A slow swing's turning point is still for a window too, but its ends lie on the same side
  // of its middle. Thirds of the window (oldest, middle, newest); the middle one centred exactly
  // (two offsets averaged where n - t is odd), so a steady drift scores zero.
  template <int K>
  bool turning(const SampleWindow<K>& w) const noexcept {
    const int n = n_, t = n / 3;
    if (!(curve_ > 0.0 && t > 0)) return false;
    const int m0 = (n - t) / 2, m1 = (n - t + 1) / 2;
    double a = 0.0, b = 0.0, c = 0.0;
    for (int j = 0; j < t; ++j) {
      c += w.x1(j);
      a += w.x1(n - 1 - j);
      b += 0.5 * (w.x1(n - 1 - m0 - j) + w.x1(n - 1 - m1 - j));
    }
    return std::fabs(a + c - 2.0 * b) / t >= curve_;
  }

 private:
  int n_ = 10;
  double band_x_ = 0.0, band_p_ = 0.0, curve_ = 0.0;
};

}  // namespace clutchctl
