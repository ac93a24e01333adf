// The velocity and acceleration of the piston from the last 2h + 1 positions: a cubic
// Savitzky-Golay fit centred h samples back (docs/EQUATIONS.md, eq (IV.6)), so that x1' and
// x1'' carry no lag and no jerk bias. The weights depend on h only and are computed once.
// Real-time safe: fixed-size weights, no allocation.
#pragma once

#include <algorithm>
#include <array>

#include "controller/robust/sample_window.hpp"

namespace clutchctl {

template <int K>
class SavitzkyGolay {
 public:
  SavitzkyGolay() = default;
  // Half width h: 1 <= h and 2h + 1 <= K (RobustParams::dyn_half is validated to that).
  explicit SavitzkyGolay(int h) noexcept : h_(h) {
    // Orthogonal basis 1, j, j^2 - m2, j^3 - r j over j = -h..h.
    double S2 = 0.0, S4 = 0.0;
    for (int j = 1; j <= h; ++j) {
      S2 += 2.0 * j * j;
      S4 += 2.0 * double(j * j) * (j * j);
    }
    const double m2 = S2 / (2 * h + 1), r = S4 / S2;
    n2_ = n3_ = 0.0;
    for (int j = -h; j <= h; ++j) {
      const double jj = double(j), q = jj * jj - m2, t = jj * (jj * jj - r);
      q_[j + h] = q;
      t_[j + h] = t;
      n2_ += q * q;
      n3_ += t * t;
    }
    S2_ = S2;
    r_ = r;
  }

  int half() const noexcept { return h_; }
  int span() const noexcept { return 2 * h_ + 1; }  // samples the fit needs

  struct Fit {
    double v = 0.0, a = 0.0;           // x1' [m/s], x1'' [m/s^2] at the centre
    double x1 = 0.0, p = 0.0;          // the centre sample
    double x1_min = 0.0, x1_max = 0.0; // over the fitted samples
  };
  // The fit over the newest span() samples of w (w.size() >= span()), period T [s].
  Fit fit(const SampleWindow<K>& w, double T) const noexcept {
    const int h = h_;
    Fit f;
    f.x1 = w.x1(h);
    f.p = w.p(h);
    const double xc = f.x1;
    double s1 = 0.0, s2 = 0.0, s3 = 0.0, xmin = xc, xmax = xc;
    for (int j = -h; j <= h; ++j) {
      const double x = w.x1(h - j);
      const double u = x - xc;
      s1 += double(j) * u;
      s2 += q_[j + h] * u;
      s3 += t_[j + h] * u;
      xmin = std::min(xmin, x);
      xmax = std::max(xmax, x);
    }
    f.v = (s1 / S2_ - r_ * s3 / n3_) / T;
    f.a = 2.0 * s2 / (n2_ * T * T);
    f.x1_min = xmin;
    f.x1_max = xmax;
    return f;
  }

 private:
  int h_ = 1;
  std::array<double, K> q_{}, t_{};  // j^2 - m2, j^3 - r j at index j + h
  double S2_ = 1.0, r_ = 0.0, n2_ = 1.0, n3_ = 1.0;
};

}  // namespace clutchctl
