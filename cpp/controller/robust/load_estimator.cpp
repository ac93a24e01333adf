#include "controller/robust/load_estimator.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/LU>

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
    : m_(m), friction_(p.friction), friction_prior_(p.friction_prior), friction_init_(p.friction_init),
      forgetting_(p.forgetting),
      dyn_noise_(p.dyn_noise), stack_cap_(std::clamp(p.rest_stack, 0, RobustParams::kMaxStack)),
      prior_weight_(p.prior_weight) {
  const LoadRange r = load_range(m, p);
  const double lo[4] = {r.lo.Kl, r.lo.Ml, r.lo.Ll, r.lo.Fc};
  const double hi[4] = {r.hi.Kl, r.hi.Ml, r.hi.Ll, r.hi.Fc};
  std::copy(lo, lo + 4, lo_);
  std::copy(hi, hi + 4, hi_);
  reset();
}

void LoadEstimator::reset() noexcept {
  // Fc from the belief where there is one, inside the projection's range.
  th_ << m_.Kl, m_.Ml, m_.Ll, friction_ ? std::clamp(friction_init_, lo_[3], hi_[3]) : 0.0;
  // Prior: a worn or replaced clutch is within a few tens of percent of the nominal one.
  const double sf = friction_ ? friction_prior_ : 0.0;
  P_.setZero();
  P_(0, 0) = std::pow(0.3 * m_.Kl, 2);
  P_(1, 1) = std::pow(0.5 * m_.Ml + 5000.0, 2);
  P_(2, 2) = std::pow(0.3 * m_.Ll, 2);
  P_(3, 3) = sf * sf;
  updates_ = 0;
  // (IV.10)'s prior: the preset (the model IV was given: a calibration's belief if there was one).
  th0_ = th_;
  for (int i = 0; i < 4; ++i) {
    sd0_(i) = P_(i, i) > 0.0 ? std::sqrt(P_(i, i)) : 1.0;
    // Without friction Fc is no parameter: a prior that holds it at 0.
    info0_(i) = P_(i, i) > 0.0 ? prior_weight_ / P_(i, i) : 1.0;
  }
  n_stack_ = 0;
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
  const double fc = friction_ ? double(d) : 0.0;
  if (stack_cap_ > 0) {
    rest_stack(x1, y, fc, 1.0 / (noise * noise));
    ++updates_;
    return;
  }
  const double e = std::exp(-th_(2) * x1);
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

void LoadEstimator::regressor(double x1, double fc, Vec4& phi) const noexcept {
  const double e = std::exp(-th_(2) * x1);
  phi << 1.0 - e, -x1, th_(0) * x1 * e, fc;  // eq (IV.3)
}

void LoadEstimator::rest_stack(double x1, double y, double fc, double w) noexcept {
  // eq (IV.10). Every rest ages the stack: each rest in it keeps the share `forgetting` of its
  // weight (a worn clutch's old rests fade). A repeat (the same side, within kSame of a rest in
  // the stack) is the same balance measured again: it joins that rest (position and value their
  // weighted means, the weight the larger of the two) and adds no weight. Any other rest enters
  // at its full weight, in place of the lightest rest once the stack is full (the oldest, or
  // an older rest after a stuck pulse, which entered with stuck_noise's weight).
  constexpr double kSame = 0.2e-3;
  int same = -1, least = 0;
  for (int k = 0; k < n_stack_; ++k) {
    StackRest& r = stack_[k];
    r.w *= forgetting_;
    r.age = std::min(r.age + 1, kMaxAge);
    // The lightest; of equally light ones (forgetting 1) the oldest.
    const StackRest& l = stack_[least];
    if (r.w < l.w || (r.w == l.w && r.age > l.age)) least = k;
    if (r.fc == fc && std::fabs(r.x1 - x1) < kSame && (same < 0 || std::fabs(r.x1 - x1) < std::fabs(stack_[same].x1 - x1)))
      same = k;
  }
  if (same >= 0) {
    StackRest& r = stack_[same];
    const double sw = r.w + w;
    r.x1 = (r.w * r.x1 + w * x1) / sw;
    r.y = (r.w * r.y + w * y) / sw;
    r.w = std::max(r.w, w);
    r.age = 0;
  } else {
    const StackRest in{x1, y, fc, w, 0};
    if (n_stack_ < stack_cap_) stack_[n_stack_++] = in;
    else stack_[least] = in;
  }
  // Gauss-Newton on sum_i w_i (y_i - y^_i)^2 + (theta - theta0)' W0 (theta - theta0) from the
  // current estimate (Ll re-linearised at every iteration), projected onto load_range.
  Mat4 H;
  Vec4 phi;
  for (int it = 0; it < kStackIterations; ++it) {
    H = info0_.asDiagonal();
    Vec4 g = info0_.cwiseProduct(th0_ - th_);
    for (int k = 0; k < n_stack_; ++k) {
      const StackRest& r = stack_[k];
      regressor(r.x1, r.fc, phi);
      const double yhat = fl_hat(r.x1) + r.fc * th_(3);
      H.noalias() += r.w * phi * phi.transpose();
      g.noalias() += r.w * (r.y - yhat) * phi;
    }
    const Vec4 step = H.ldlt().solve(g);
    const double v[4] = {th_(0) + step(0), th_(1) + step(1), th_(2) + step(2), th_(3) + step(3)};
    project(v);
  }
  // The covariance the gate of the friction band and p_std read: the inverse information
  // (without friction Fc is no parameter: no variance, as in the RLS).
  P_ = H.inverse();
  P_ = 0.5 * (P_ + P_.transpose());
  if (!friction_) {
    P_.row(3).setZero();
    P_.col(3).setZero();
  }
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
  // A saved estimate is the prior of (IV.10) from here on (as a calibration would be).
  th0_ = th_;
}

}  // namespace clutchctl
