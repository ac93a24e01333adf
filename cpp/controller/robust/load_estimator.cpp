#include "controller/robust/load_estimator.hpp"

#include <algorithm>
#include <cmath>

namespace clutchctl {

LoadRange load_range(const ActuatorModel& m, const RobustParams& p) noexcept {
  // The projection of LoadEstimator::rest() and set_load().
  LoadRange r;
  r.lo.Kl = 0.5 * m.Kl;
  r.hi.Kl = 1.6 * m.Kl;
  r.lo.Ml = 0.0;
  r.hi.Ml = 4.0 * m.Ml + 2e4;
  r.lo.Ll = 0.4 * m.Ll;
  r.hi.Ll = 2.5 * m.Ll;
  r.lo.Fc = 0.0;
  r.hi.Fc = p.friction ? p.friction_max : 0.0;
  return r;
}

LoadEstimator::LoadEstimator(const ActuatorModel& m, const RobustParams& p) noexcept
    : m_(m), friction_(p.friction), friction_prior_(p.friction_prior), forgetting_(p.forgetting),
      dyn_noise_(p.dyn_noise) {
  const LoadRange r = load_range(m, p);
  const double lo[4] = {r.lo.Kl, r.lo.Ml, r.lo.Ll, r.lo.Fc};
  const double hi[4] = {r.hi.Kl, r.hi.Ml, r.hi.Ll, r.hi.Fc};
  std::copy(lo, lo + 4, lo_);
  std::copy(hi, hi + 4, hi_);
  reset();
}

void LoadEstimator::reset() noexcept {
  th_ << m_.Kl, m_.Ml, m_.Ll, 0.0;
  // Prior: a worn or replaced clutch is within a few tens of percent of the nominal one.
  const double sf = friction_ ? friction_prior_ : 0.0;
  P_.setZero();
  P_(0, 0) = std::pow(0.3 * m_.Kl, 2);
  P_(1, 1) = std::pow(0.5 * m_.Ml + 5000.0, 2);
  P_(2, 2) = std::pow(0.3 * m_.Ll, 2);
  P_(3, 3) = sf * sf;
  updates_ = 0;
  path_end();
}

double LoadEstimator::fl_hat(double x1) const noexcept {
  return th_(0) * (1.0 - std::exp(-th_(2) * x1)) - th_(1) * x1;
}

void LoadEstimator::path_shape(double x1, double& f0, double& f1) const noexcept {
  const double e = std::exp(-th_(2) * x1);
  f0 = 1.0 - e;            // d fl / d Kl
  f1 = th_(0) * x1 * e;    // d fl / d Ll
}

void LoadEstimator::path_reset() noexcept {
  bk_ = bl_ = 0.0;
  pc_[0] = std::pow(0.3 * m_.Kl, 2);
  pc_[1] = 0.0;
  pc_[2] = std::pow(0.3 * m_.Ll, 2);
}

void LoadEstimator::path_end() noexcept {
  bias_dir_ = 0;
  path_reset();
}

double LoadEstimator::x3_target(double x1, int d) const noexcept {
  double b = 0.0;
  if (d == bias_dir_) {
    double f0, f1;
    path_shape(x1, f0, f1);
    b = f0 * bk_ + f1 * bl_;
  }
  return m_.V(x1) / m_.A * (fl_hat(x1) + double(d) * th_(3) + b + m_.A * m_.P0);  // eq (IV.1)
}

double LoadEstimator::slope(double x1, int d) const noexcept {
  constexpr double h = 0.1e-3;
  const double s = (x3_target(x1 + h, d) - x3_target(x1 - h, d)) / (2.0 * h);
  // Where the load is flat the air fixes the position poorly; never plan as if it were free.
  return std::max(s, 0.3 * m_.A * m_.P0);
}

void LoadEstimator::rest(double x1, double p, int d, double noise) noexcept {
  // eq (IV.3): the static balance A (p - P0) = fl(x1) + d Fc, linearised in Ll.
  const double y = m_.A * (p - m_.P0);
  const double e = std::exp(-th_(2) * x1);
  const double fc = friction_ ? double(d) : 0.0;
  const double yhat = th_(0) * (1.0 - e) - th_(1) * x1 + fc * th_(3);
  Vec4 phi;
  phi << 1.0 - e, -x1, th_(0) * x1 * e, fc;  // d yhat / d theta (Ll enters non-linearly)
  // eq (IV.4): RLS with forgetting.
  const Vec4 Pphi = P_ * phi;
  const double lam = forgetting_;
  const Vec4 g = Pphi / (lam * noise * noise + phi.dot(Pphi));
  th_ += g * (y - yhat);
  P_ = (P_ - g * Pphi.transpose()) / lam;
  P_ = 0.5 * (P_ + P_.transpose());  // stays symmetric in floating point
  // Projection onto plausible clutches.
  const double v[4] = {th_(0), th_(1), th_(2), th_(3)};
  project(v);
  ++updates_;
}

void LoadEstimator::path_sample(double x1, double p, double v, double a) noexcept {
  // eq (IV.2): the dynamic balance's residual load while sliding.
  const double y = m_.A * (p - m_.P0) - m_.M * a - m_.D * v;
  // Not into the RLS: a one-way sweep cannot tell Kl, Ml, Ll and Fc apart, and the estimate
  // drifts onto its bounds. What the move needs is the estimate's error along its own path,
  // in the two shapes a wrong clutch gives it (a wrong Kl and a wrong Ll): a small RLS of
  // those (eq (IV.5)), from the preset's prior again at every rest and reversal.
  const int d = v > 0.0 ? 1 : -1;
  if (d != bias_dir_) {
    bias_dir_ = d;
    path_reset();
  }
  double f0, f1;
  path_shape(x1, f0, f1);
  const double err = y - fl_hat(x1) - double(d) * th_(3) - (f0 * bk_ + f1 * bl_);
  const double q0 = pc_[0] * f0 + pc_[1] * f1, q1 = pc_[1] * f0 + pc_[2] * f1;
  const double den = dyn_noise_ * dyn_noise_ + f0 * q0 + f1 * q1;
  const double g0 = q0 / den, g1 = q1 / den;
  bk_ = std::clamp(bk_ + g0 * err, -0.5 * m_.Kl, 0.5 * m_.Kl);
  bl_ = std::clamp(bl_ + g1 * err, -0.5 * m_.Ll, 0.5 * m_.Ll);
  pc_[0] -= g0 * q0;
  pc_[1] -= g0 * q1;
  pc_[2] -= g1 * q1;
}

LoadEstimate LoadEstimator::load(double x1_ref) const noexcept {
  LoadEstimate L;
  L.Kl = th_(0);
  L.Ml = th_(1);
  L.Ll = th_(2);
  L.Fc = th_(3);
  const double e = std::exp(-th_(2) * x1_ref);
  Vec4 phi;
  phi << 1.0 - e, -x1_ref, th_(0) * x1_ref * e, 0.0;
  L.p_std = std::sqrt(std::max(0.0, phi.dot(P_ * phi))) / m_.A;
  L.updates = updates_;
  return L;
}

void LoadEstimator::project(const double (&v)[4]) noexcept {
  for (int i = 0; i < 4; ++i)
    if (std::isfinite(v[i])) th_(i) = std::clamp(v[i], lo_[i], hi_[i]);
}

void LoadEstimator::set_load(const LoadEstimate& L) noexcept {
  const double v[4] = {L.Kl, L.Ml, L.Ll, L.Fc};
  project(v);
  updates_ = std::max(0, L.updates);
}

}  // namespace clutchctl
