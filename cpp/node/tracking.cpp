#include "node/tracking.hpp"

#include <algorithm>
#include <cmath>

namespace clutchctl::node {

namespace {
// The static chamber pressure that holds the piston at x1 against `force` (model (1) at rest).
double p_static(const ActuatorModel& m, double force) noexcept { return m.P0 + force / m.A; }
}  // namespace

// The limit: the whole stroke's air (from the rest stop at P0 to x1_max held against the
// strongest load, the model's times 1 + load_tolerance), moved at the surest flow the valves are
// relied on for (the rationality monitors' orifice bounds), in the slower direction: supply into
// the pressure that holds x1_max against the model's load; exhaust out of the pressure that
// holds the target + the band against the weakest load less half the friction band (the piston
// is at least that far up while the episode lasts). Times time_margin, plus the opening pipeline. Where that exhaust
// flow is not guaranteed (near the rest stop the chamber is close to P0), an exhaust episode
// has no limit: the monitor cannot tell a slow vent from a fault there.
TrackingMonitor::TrackingMonitor(const TrackingParams& t, const RationalityParams& r,
                                 const ControllerParams& c) noexcept
    : on_(t.enabled && r.enabled),
      band_(t.error_band),
      margin_(t.time_margin),
      tol_(t.load_tolerance),
      friction_(0.5 * r.friction_band),
      rt0_(c.model.R * c.model.T0),
      dt_(c.period),
      pipeline_(r.open_pipeline_ticks),
      m_(c.model),
      probe_(r, c),
      quarter_(std::clamp(static_cast<int>(std::lround(0.25 * t.creep_window / c.period)), 1, kCreepWindowMax / 4)),
      fpart_(std::clamp(static_cast<int>(std::lround(0.2 * t.force_window / c.period)), 0, kCreepWindowMax / 4)),
      ring_len_(5 * std::max(quarter_, fpart_) + kVel + 2),
      confirm_(static_cast<int>(std::lround(t.creep_confirm / c.period))),
      quarter_min_(t.creep_rate * quarter_ * c.period),
      force_min_(t.force_rate * fpart_ * c.period),
      force_band_(t.force_band) {
  const double strong = (1.0 + tol_) * m_.fl(m_.x1_max);
  air_ = p_static(m_, strong) * m_.V(m_.x1_max) - m_.V(0.0) * m_.P0;  // [J]
  // Supply into the pressure that holds x1_max against the model's load (against the strongest
  // the surest supply flow from 0.6 PS is zero near the top on valveset II).
  supply_limit_ = ticks_for(probe_.w_supply_min(p_static(m_, m_.fl(m_.x1_max))));
}

int TrackingMonitor::ticks_for(double w) const noexcept {
  if (!(w > 0.0)) return kRunMax;
  const double ticks = margin_ * air_ / (rt0_ * w) / dt_;
  return ticks < double(kRunMax - pipeline_) ? static_cast<int>(std::ceil(ticks)) + pipeline_ : kRunMax;
}

int TrackingMonitor::exhaust_limit(double x1_ref) const noexcept {
  const double weak = std::max(0.0, (1.0 - tol_) * m_.fl(x1_ref + band_) - friction_);
  return ticks_for(probe_.w_exhaust_min(p_static(m_, weak)));
}

bool TrackingMonitor::tick(double x1, double p, double x1_ref, bool supply, bool exhaust) noexcept {
  if (!on_ || !std::isfinite(x1) || !std::isfinite(p) || !std::isfinite(x1_ref)) return false;
  const double e = x1 - x1_ref;
  const int dir = e < 0.0 ? 1 : -1;
  // A new target, or the error on the other side, starts a new episode with its own budget.
  if (std::fabs(x1_ref - ref_) > band_ || dir != dir_) {
    run_ = 0, ref_ = x1_ref, dir_ = dir, age_ = 0, creep_ = 0, sum_ = 0.0, x1_start_ = x1, sum_p_ = 0.0, p_start_ = p;
    // Both directions get the slower one's budget for this target: a controller's pulses lose
    // their opening delay, and the larger budget keeps the evaluation free of trips.
    limit_ = std::max(supply_limit_, exhaust_limit(x1_ref));
  }
  const double ae = std::fabs(e);
  sum_ += x1 - x1_start_;  // from the episode's first position: the running sums stay small
  sum_p_ += p - p_start_;
  ring_[pos_] = sum_;
  ring_p_[pos_] = sum_p_;
  const int now = pos_;
  pos_ = pos_ + 1 < ring_len_ ? pos_ + 1 : 0;
  if (age_ < kRunMax) ++age_;
  auto idx = [&](int back) { int a = now - back; return a < 0 ? a + ring_len_ : a; };
  auto at = [&](int back) { return ring_[idx(back)]; };
  // The mean positions of the latest five parts of `part` ticks (xm[0] the oldest), and the
  // smallest of the four steps by which each lies farther from today's target than the one
  // before [m].
  auto away = [&](int part, double* xm) {
    double least = 1e300;
    for (int i = 0; i < 5; ++i) {
      const int back = (4 - i) * part;
      xm[i] = (at(back) - at(back + part)) / part + x1_start_;
      if (i > 0) least = std::min(least, std::fabs(xm[i] - x1_ref) - std::fabs(xm[i - 1] - x1_ref));
    }
    return least;
  };
  double xm[5];
  // The creep: the piston's mean position over five consecutive quarters of creep_window of
  // this episode (the same target and side all along), each farther from today's target than
  // the one before by more than creep_rate x the quarter. Means, not single samples, so that an
  // oscillation (a limit cycle, valve pulses) shorter than a part does not read as a creep; four
  // steps in a row, so that one jump (a stroke's end, a stick-slip), which moves one or two of
  // them, does not either. Positions, not errors: a target moved within the band (no new
  // episode) is no creep.
  bool creeping = false;
  if (ae > band_ && age_ > 5 * quarter_) {
    const double least = away(quarter_, xm);
    if (quarter_min_ > 0.0) max_creep_ = std::max(max_creep_, least / quarter_min_);
    creeping = least > quarter_min_;
  }
  // The force creep: five parts of a fifth of force_window, each part's mean position farther
  // from the target than the one before by more than force_rate x the part: the piston slid
  // away all along, so friction held one direction. Then model (1) averaged over a part,
  // A (p - P0) - fl(x1) - D x2 - M x2' = -F_f (x2's mean from the positions at the part's ends,
  // x2' from the velocities there over kVel ticks), may not have grown against that motion
  // (more upward force while it sinks, less while it rises) from the first part to the last by
  // more than force_band (the sliding friction's own change, Fs - Fc: 50 N on the truck, and
  // the means' noise) plus the load error's share of the model load's change. A pressure
  // reading that ramps moves it by A x the ramp x 4 parts: 123 N at 1 bar/s.
  bool forcing = false;
  if (ae > band_ && fpart_ > 0 && age_ > 5 * fpart_ + kVel + 1 && away(fpart_, xm) > force_min_) {
    const double T = fpart_ * dt_;
    auto x_at = [&](int back) { return at(back) - at(back + 1) + x1_start_; };  // the sample `back` ticks ago
    auto v_at = [&](int back) { return (x_at(back) - x_at(back + kVel)) / (kVel * dt_); };
    auto balance = [&](int i) {  // part i (0: the oldest)
      const int end = (4 - i) * fpart_, before = end + fpart_;  // its last sample; the one before its first
      const double pm = (ring_p_[idx(end)] - ring_p_[idx(before)]) / fpart_ + p_start_;
      return m_.A * (pm - m_.P0) - m_.fl(xm[i]) - m_.D * (x_at(end) - x_at(before)) / T -
             m_.M * (v_at(end) - v_at(before)) / T;
    };
    const double against = dir * (balance(4) - balance(0));  // below the target (dir +1) it sinks
    const double limit = force_band_ + tol_ * std::fabs(m_.fl(xm[4]) - m_.fl(xm[0]));
    if (limit > 0.0) max_force_ = std::max(max_force_, against / limit);
    forcing = against > limit;
  }
  creep_ = creeping || forcing ? creep_ + 1 : 0;
  if (creep_ > confirm_) {
    rule_ = creeping ? Rule::Creep : Rule::Force;
    return true;
  }
  if (ae <= band_) {
    run_ = 0;
    return false;
  }
  const bool toward = (dir > 0 && supply) || (dir < 0 && exhaust);
  if (toward && run_ < kRunMax) ++run_;
  if (limit_ < kRunMax) max_ratio_ = std::max(max_ratio_, double(run_) / limit_);
  if (run_ > limit_) {
    rule_ = Rule::Stroke;
    return true;
  }
  return false;
}

DriftMonitor::DriftMonitor(const DriftParams& d, const RationalityParams& r, const ControllerParams& c) noexcept
    : on_(d.enabled && r.enabled),
      m_(c.model),
      x1_band_(r.x1_band),
      p_band_(r.p_band),
      k_(d.leak_rate * c.period),
      bands_(d.threshold_bands),
      closed_mask_((1u << (r.close_pipeline_ticks + 1)) - 1u) {}

void DriftMonitor::reset() noexcept {
  have_ = false;
  hi_ = lo_ = 0.0;
}

void DriftMonitor::on_command(bool supply, bool exhaust) noexcept {
  open_hist_ = (open_hist_ << 1) | ((supply || exhaust) ? 1u : 0u);
}

bool DriftMonitor::tick(bool fresh, double x1, double p) noexcept {
  if (!on_) return false;
  // Any valve that may still move air (the closing pipeline): the segment ends.
  if (open_hist_ & closed_mask_) {
    reset();
    return false;
  }
  if (!fresh) return false;
  const double pv = p * m_.V(x1);
  if (!have_) {
    have_ = true;
    last_ = pv;
    return false;
  }
  const double d = pv - last_;
  last_ = pv;
  const double band = m_.V(x1) * p_band_ + p * m_.A * x1_band_;  // one reading's band [J]
  const double h = bands_ * band;
  // A step beyond the threshold in one sample is no slow drift: the rate and air-balance
  // monitors judge it (and name it); the CUSUM starts again from the new value.
  if (std::fabs(d) > h) {
    hi_ = lo_ = 0.0;
    return false;
  }
  hi_ = std::max(0.0, hi_ + d - k_);
  lo_ = std::max(0.0, lo_ - d - k_);
  const double ratio = std::max(hi_, lo_) / h;
  if (ratio > max_ratio_) max_ratio_ = ratio;
  return ratio > 1.0;
}

}  // namespace clutchctl::node
