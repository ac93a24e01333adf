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
      ring_len_(5 * quarter_ + 1),
      confirm_(static_cast<int>(std::lround(t.creep_confirm / c.period))),
      quarter_min_(t.creep_rate * quarter_ * c.period) {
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

bool TrackingMonitor::tick(double x1, double x1_ref, bool supply, bool exhaust) noexcept {
  if (!on_ || !std::isfinite(x1) || !std::isfinite(x1_ref)) return false;
  const double e = x1 - x1_ref;
  const int dir = e < 0.0 ? 1 : -1;
  // A new target, or the error on the other side, starts a new episode with its own budget.
  if (std::fabs(x1_ref - ref_) > band_ || dir != dir_) {
    run_ = 0, ref_ = x1_ref, dir_ = dir, age_ = 0, creep_ = 0, sum_ = 0.0, x1_start_ = x1;
    // Both directions get the slower one's budget for this target: a controller's pulses lose
    // their opening delay, and the larger budget keeps the evaluation free of trips.
    limit_ = std::max(supply_limit_, exhaust_limit(x1_ref));
  }
  // The creep: the piston's mean position over five consecutive equal parts of the latest
  // stretch of this episode (the same target and side all along), each part's mean farther from
  // today's target than the one before by more than creep_rate x the part. Means, not single
  // samples, so that an oscillation (a limit cycle, valve pulses) shorter than a part does not
  // read as a creep; four steps in a row, so that one jump (a stroke's end, a stick-slip), which
  // moves one or two of them, does not either. Positions, not errors: a target moved within the
  // band (no new episode) is no creep. Two scales, parts of a quarter and an eighth of
  // creep_window, the shorter asking for 4x creep_rate: a fast creep trips sooner.
  const double ae = std::fabs(e);
  sum_ += x1 - x1_start_;  // from the episode's first position: the running sum stays small
  ring_[pos_] = sum_;
  const int now = pos_;
  pos_ = pos_ + 1 < ring_len_ ? pos_ + 1 : 0;
  if (age_ < kRunMax) ++age_;
  auto at = [&](int back) { int a = now - back; return ring_[a < 0 ? a + ring_len_ : a]; };
  bool creeping = false;
  if (ae > band_) {
    const int scales[2] = {quarter_, std::max(1, quarter_ / 2)};
    for (const int part : scales) {
      if (creeping || age_ <= 5 * part) continue;  // the episode is younger than this scale
      double least = 1e300;  // the smallest step's growth [m]
      double prev = 0.0;
      for (int i = 4; i >= 0; --i) {  // the oldest part first
        const double mean = (at(i * part) - at((i + 1) * part)) / part + x1_start_;
        const double d = std::fabs(mean - x1_ref);
        if (i < 4) least = std::min(least, d - prev);
        prev = d;
      }
      // The shorter scale asks for 4x the rate: its parts are not much longer than a limit
      // cycle's period, whose wander must not read as a creep.
      const double need = part == quarter_ ? quarter_min_ : quarter_min_ * 4.0 * part / quarter_;
      if (need > 0.0) max_creep_ = std::max(max_creep_, least / need);
      creeping = least > need;
    }
  }
  creep_ = creeping ? creep_ + 1 : 0;
  if (creep_ > confirm_) {
    creep_tripped_ = true;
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
    creep_tripped_ = false;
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
