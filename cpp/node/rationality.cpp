#include "node/rationality.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "can/frames.hpp"

namespace clutchctl::node {

namespace fault = can::fault;

namespace {
constexpr double kKappa = 1.4;  // the orifice law of the realistic plants (air)

double psi(double x) noexcept {
  return std::sqrt(2.0 * kKappa / (kKappa - 1.0) * (std::pow(x, 2.0 / kKappa) - std::pow(x, (kKappa + 1.0) / kKappa)));
}
// The critical ratio and psi there, once at load time (they were two pow calls per flow bound).
const double kRc = std::pow(2.0 / (kKappa + 1.0), kKappa / (kKappa - 1.0));
const double kPsiRc = psi(kRc);

// Normalised orifice flow function psi(r), r = p_down / p_up, divided by its choked maximum.
double orifice_fraction(double r) noexcept {
  if (!(r < 1.0)) return 0.0;
  return r <= kRc ? 1.0 : psi(r) / kPsiRc;
}

// The largest net force on the piston over the stroke [N]: full supply pressure on the area
// plus the largest load force (|fl| <= Kl + Ml x1_max).
double max_force(const ActuatorModel& m) noexcept { return m.A * (m.PS - m.P0) + m.Kl + m.Ml * m.x1_max; }
}  // namespace

Rationality::Rationality(const RationalityParams& r, const ControllerParams& c) noexcept
    : r_(r),
      m_(c.model),
      dt_(c.period),
      rt0_(c.model.R * c.model.T0),
      umax_(rated_umax(c.model)),
      w_max_(r.flow_max_factor * rated_umax(c.model)),
      ps_min_(r.ps_min_fraction * c.model.PS),
      // Terminal velocity under the largest force: the damping D is what bounds x2 in (1).
      v_max_(c.model.D > 0.0 ? max_force(c.model) / c.model.D : std::numeric_limits<double>::infinity()),
      a_max_(max_force(c.model) / c.model.M),
      open_mask_((1u << (r.open_pipeline_ticks + 1)) - 1u),
      close_mask_((1u << (r.close_pipeline_ticks + 1)) - 1u) {
  hold_k_[0] = 0.0;
  for (int i = 1; i <= kMaxWindow; ++i) {
    const double T = i * dt_;
    hold_k_[i] = m_.M * 4.0 / (T * T) + m_.D * 2.0 / T;
  }
  reset();
}

void Rationality::reset() noexcept {
  count_ = head_ = since_sample_ = 0;
  stuck_run_ = observer_run_ = 0;
  lo_ = hi_ = 0.0;
  innov_ = 0.0;
  observer_on_ = false;
}

void Rationality::on_command(bool supply, bool exhaust) noexcept {
  supply_hist_ = (supply_hist_ << 1) | (supply ? 1u : 0u);
  exhaust_hist_ = (exhaust_hist_ << 1) | (exhaust ? 1u : 0u);
}

// Surest flows: the orifice law with the lowest supply pressure relied on, the reading taken at
// the edge of its band that gives the smaller flow.
double Rationality::w_supply_min(double p) const noexcept {
  return r_.flow_min_factor * umax_ * (ps_min_ / m_.PS) * orifice_fraction((p + r_.p_band) / ps_min_);
}
double Rationality::w_exhaust_min(double p) const noexcept {
  const double pu = p - r_.p_band;
  if (!(pu > m_.P0)) return 0.0;
  return r_.flow_min_factor * umax_ * (pu / m_.PS) * orifice_fraction(m_.P0 / pu);
}
// The controller's nominal (ideal) valve: +-Umax until the chamber reaches PS or P0.
double Rationality::w_nominal(bool s, bool e, double p) const noexcept {
  double w = 0.0;
  if (s && p < m_.PS) w += umax_;
  if (e && p > m_.P0) w -= umax_;
  return w;
}

std::uint16_t Rationality::rate(const Entry& now) const noexcept {
  if (count_ == 0) return 0;
  const Entry& prev = ring_[(head_ + kMaxWindow - 1) % kMaxWindow];
  const double span = since_sample_ * dt_;
  std::uint16_t bits = 0;
  const double dx = std::fabs(now.x1 - prev.x1);
  if (dx > r_.rate_margin * v_max_ * span + 2.0 * r_.x1_band) bits |= fault::kPositionRate;
  // The velocity cannot change by more than the largest force allows in one tick (x2' <=
  // F / M), except where a dead stop takes it away at once: the second difference of three
  // consecutive readings is bounded.
  if (count_ >= 2 && since_sample_ == 1 && prev.gap == 1) {
    const Entry& before = ring_[(head_ + kMaxWindow - 2) % kMaxWindow];
    const double d0 = prev.x1 - before.x1, d1 = now.x1 - prev.x1;
    const double reach = std::fabs(d0) + r_.stop_margin;  // a stop this close may have been hit
    const bool near_stop = now.x1 < reach || now.x1 > m_.x1_max - reach;
    if (!near_stop && std::fabs(d1 - d0) > r_.rate_margin * a_max_ * dt_ * dt_ + 4.0 * r_.x1_band)
      bits |= fault::kPositionRate;
  }
  // dp = (R T0 dm - p A dx) / V: the largest flow plus the piston's own compression (from the
  // measured dx, so a fast stroke does not widen the bound for a pressure at rest).
  const double v_small = std::max(std::min(m_.V(now.x1), m_.V(prev.x1)), 0.1 * m_.V0);
  const double p_hi = std::max(now.p, prev.p);
  const double dp_max =
      r_.rate_margin * (rt0_ * w_max_ * span + p_hi * m_.A * (dx + 2.0 * r_.x1_band)) / v_small +
      2.0 * r_.p_band;
  if (std::fabs(now.p - prev.p) > dp_max) bits |= fault::kPressureRate;
  return bits;
}

// The air balance over every window ending now: measured x3 change against the bounds the
// commanded valves allow. A violation on a reading that stayed inside its band is "stuck".
std::uint16_t Rationality::balance(const Entry& now) noexcept {
  std::uint16_t found = 0;
  double x_lo = now.x1, x_hi = now.x1, p_lo = now.p, p_hi = now.p;
  // fl'(x_lo) for held_force, recomputed only when x_lo moves: at rest one exp per tick, not
  // one per window length (24 by default). This loop is most of the monitors' cost per tick.
  double stiff_x = std::numeric_limits<double>::quiet_NaN(), stiffness = 0.0;
  const int n = std::min(count_, r_.window_ticks);
  const double x_band2 = 2.0 * r_.x1_band, x_top = m_.x1_max - r_.stop_margin;
  for (int i = 1; i <= n; ++i) {
    const Entry& e = ring_[static_cast<unsigned>(head_ + kMaxWindow - i) & (kMaxWindow - 1u)];
    x_lo = std::min(x_lo, e.x1), x_hi = std::max(x_hi, e.x1);
    p_lo = std::min(p_lo, e.p), p_hi = std::max(p_hi, e.p);
    // At rest away from the stops over these i ticks (held_force's premise).
    const bool still = i >= 4 && !(x_hi - x_lo > x_band2) && !(x_lo < r_.stop_margin || x_hi > x_top);
    if (still && !(x_lo == stiff_x)) {
      stiff_x = x_lo;
      stiffness = m_.Kl * m_.Ll * std::exp(-m_.Ll * x_lo) + m_.Ml;  // largest |fl'| on the band
    }
    if (still && held_force(x_lo, x_hi, p_lo, p_hi, i, stiffness)) {
      found |= fault::kPositionStuck;
      break;
    }
    const double d = now.pv - e.pv, tol = now.err + e.err;
    if (d >= (now.lo - e.lo) - tol && d <= (now.hi - e.hi) + tol) continue;
    const bool x_stuck = x_hi - x_lo <= x_band2;
    const bool p_stuck = p_hi - p_lo <= 2.0 * r_.p_band;
    if (x_stuck) found |= fault::kPositionStuck;
    if (p_stuck) found |= fault::kPressureStuck;
    if (!x_stuck && !p_stuck) found |= fault::kModelInconsistent;
    break;  // the shortest violated window names the fault
  }
  stuck_run_ = found ? std::min(stuck_run_ + 1, 1 << 20) : 0;
  return stuck_run_ >= r_.confirm_ticks ? found : 0;
}

// A piston at rest away from the stops (the reading stayed in its band over `ticks` ticks)
// holds the force balance of (1): A (p - P0) = fl(x1) + M x2' + D x2, with x2 and x2' as small
// as the band allows and friction up to friction_band. A pressure that moved by more is
// force no still piston can hold: the position reading is stuck.
// The caller checks that premise (balance()) and passes stiffness, the largest |fl'| on the
// band: Kl Ll exp(-Ll x_lo) + Ml.
bool Rationality::held_force(double x_lo, double x_hi, double p_lo, double p_hi, int ticks,
                             double stiffness) const noexcept {
  const double band = x_hi - x_lo;
  const double f_tol = r_.friction_band + band * (r_.rate_margin * stiffness + hold_k_[ticks]);
  return (p_hi - p_lo) * m_.A > f_tol + 2.0 * r_.p_band * m_.A;
}

std::uint16_t Rationality::observe(double pv, bool fresh) noexcept {
  if (!fresh) return observer_run_ >= r_.observer_ticks ? fault::kModelInconsistent : 0;
  if (!observer_on_) {
    x3_hat_ = pv;
    observer_on_ = true;
  }
  innov_ = pv - x3_hat_;
  max_innov_ = std::max(max_innov_, std::fabs(innov_));
  x3_hat_ += r_.observer_gain * innov_;
  observer_run_ = std::fabs(innov_) > r_.observer_threshold ? std::min(observer_run_ + 1, 1 << 20) : 0;
  return observer_run_ >= r_.observer_ticks ? fault::kModelInconsistent : 0;
}

std::uint16_t Rationality::tick(bool fresh, double x1, double p) noexcept {
  if (!r_.enabled) return 0;
  // The air of the period just ended, from the commands that may have acted in it.
  // Surely open: every command that may act now (the opening pipeline) said open; maybe open:
  // any command of the closing pipeline did.
  const bool s_sure = (supply_hist_ & open_mask_) == open_mask_, e_sure = (exhaust_hist_ & open_mask_) == open_mask_;
  const bool s = (supply_hist_ & close_mask_) != 0, e = (exhaust_hist_ & close_mask_) != 0;
  const Entry* last = count_ > 0 ? &ring_[(head_ + kMaxWindow - 1) % kMaxWindow] : nullptr;
  const double p_last = last ? last->p : p, x_last = last ? last->x1 : x1;
  const double q = rt0_ * dt_;
  if (count_ > 0) {
    lo_ += q * ((s_sure ? w_supply_min(p_last) : 0.0) - (e ? w_max_ : 0.0));
    hi_ += q * ((s ? w_max_ : 0.0) - (e_sure ? w_exhaust_min(p_last) : 0.0));
  }
  // The observer runs on the nominal flow of the latest command, between samples too.
  if (observer_on_) {
    const double V = m_.V(x_last);
    x3_hat_ += q * w_nominal(supply_hist_ & 1u, exhaust_hist_ & 1u, x3_hat_ / std::max(V, 0.1 * m_.V0));
  }
  ++since_sample_;
  if (!fresh) return observe(0.0, false);

  Entry now;
  now.x1 = x1;
  now.p = p;
  const double V = m_.V(x1);
  now.pv = p * V;
  now.err = V * r_.p_band + p * m_.A * r_.x1_band + m_.A * r_.x1_band * r_.p_band;
  now.lo = lo_;
  now.hi = hi_;
  now.gap = since_sample_;
  std::uint16_t bits = rate(now) | balance(now) | observe(now.pv, true);
  ring_[head_] = now;
  head_ = (head_ + 1) % kMaxWindow;
  if (count_ < kMaxWindow) ++count_;
  since_sample_ = 0;
  return bits;
}

}  // namespace clutchctl::node
