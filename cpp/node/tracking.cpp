#include "node/tracking.hpp"

#include <algorithm>
#include <cmath>

namespace clutchctl::node {

namespace {
// The static chamber pressure that holds the piston at x1 against `force` (model (1) at rest).
double p_static(const ActuatorModel& m, double force) noexcept { return m.P0 + force / m.A; }
}  // namespace

// The limit: the whole stroke's air (from the rest stop at P0 to x1_max held, the strongest
// load), moved at the surest flow the valves are relied on for in the slower direction: supply
// into the pressure that holds x1_max against the strongest load, exhaust out of the pressure
// that holds error_band against the weakest load less the friction a piston may hold at rest
// (below error_band no target is off by the band from above). Times time_margin, plus the
// opening pipeline.
TrackingMonitor::TrackingMonitor(const TrackingParams& t, const RationalityParams& r,
                                 const ControllerParams& c) noexcept
    : on_(t.enabled && r.enabled), band_(t.error_band) {
  const ActuatorModel& m = c.model;
  const Rationality probe(r, c);
  const double strong = (1.0 + t.load_tolerance) * m.fl(m.x1_max);
  const double weak = std::max(0.0, (1.0 - t.load_tolerance) * m.fl(t.error_band) - 0.5 * r.friction_band);
  const double air = p_static(m, strong) * m.V(m.x1_max) - m.V(0.0) * m.P0;  // [J]
  const double w_sup = probe.w_supply_min(p_static(m, strong));
  const double w_exh = probe.w_exhaust_min(p_static(m, weak));
  const double w = std::min(w_sup, w_exh);
  const double rt0 = m.R * m.T0;
  const double ticks = w > 0.0 ? t.time_margin * air / (rt0 * w) / c.period : 1e9;
  limit_ = static_cast<int>(std::min(1e9, std::ceil(ticks))) + r.open_pipeline_ticks;
}

bool TrackingMonitor::tick(double x1, double x1_ref, bool supply, bool exhaust) noexcept {
  if (!on_ || !std::isfinite(x1) || !std::isfinite(x1_ref)) return false;
  // A new target starts a new episode: the stroke to it gets the whole budget.
  if (std::fabs(x1_ref - ref_) > band_) run_ = 0, ref_ = x1_ref;
  const double e = x1 - x1_ref;
  if (std::fabs(e) <= band_) {
    run_ = 0;
    return false;
  }
  const bool toward = (e < 0.0 && supply) || (e > 0.0 && exhaust);
  if (toward && run_ < kRunMax) ++run_;
  if (run_ > max_run_) max_run_ = run_;
  return run_ > limit_;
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
  hi_ = std::max(0.0, hi_ + d - k_);
  lo_ = std::max(0.0, lo_ - d - k_);
  const double band = m_.V(x1) * p_band_ + p * m_.A * x1_band_;  // one reading's band [J]
  const double h = bands_ * band;
  const double ratio = std::max(hi_, lo_) / h;
  if (ratio > max_ratio_) max_ratio_ = ratio;
  return ratio > 1.0;
}

}  // namespace clutchctl::node
