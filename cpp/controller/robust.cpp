#include "controller/robust.hpp"

#include <algorithm>
#include <cmath>

namespace clutchctl {

namespace {
constexpr std::int64_t kNever = -(std::int64_t(1) << 40);
inline int valve_of(int w) noexcept { return w > 0 ? 0 : 1; }  // supply 0, exhaust 1
inline int sgn_int(double v) noexcept { return (v > 0.0) - (v < 0.0); }
// A friction estimate below this [N] is not taken for friction (noise, a fitted offset).
constexpr double kFrictionSure = 20.0;
// Rest to rest, a piston that moved less than this [m] did not move (position noise).
constexpr double kMoved = 20e-6;
}  // namespace

const char* to_string(RobustMode m) noexcept {
  switch (m) {
    case RobustMode::Settle: return "settle";
    case RobustMode::Move: return "move";
    case RobustMode::Pulse: return "pulse";
    case RobustMode::Hold: return "hold";
    case RobustMode::Release: return "release";
  }
  return "unknown";
}

std::string RobustParams::validate() const {
  const std::string e = validate_fields(*this);
  if (!e.empty()) return e;
  if (!(fine_max >= fine_min)) return must_be("fine_max", "at least fine_min", fine_max);
  // An aim longer than the shortest move that uses it would end that move before it starts.
  if (!(land_max <= land_min)) return must_be("land_max", "at most land_min", land_max);
  return {};
}

RobustCore::RobustCore(const ActuatorModel& m, const RobustParams& p, double period,
                       double near_zero) noexcept
    : m_(m), p_(p), orifice_(p.valves.kappa), T_(period), near_zero_(near_zero) {
  const double rated = rated_umax(m);
  umax_[0] = p.valves.umax_supply > 0.0 ? p.valves.umax_supply : rated;
  umax_[1] = p.valves.umax_exhaust > 0.0 ? p.valves.umax_exhaust : umax_[0];
  const ValveBelief& v = p.valves;
  const double dead = p.predict_delays ? v.dead_time : 0.0;
  const double on = p.predict_delays ? 1.0 : 0.0;
  open_lag_[0] = dead + on * v.supply_open_delay;
  open_lag_[1] = dead + on * v.exhaust_open_delay;
  close_lag_[0] = dead + on * v.supply_close_delay;
  close_lag_[1] = dead + on * v.exhaust_close_delay;
  // Rest needs the true valves quiet: the longest configured lag whether or not IV predicts it.
  const double lag = v.dead_time + std::max(v.supply_close_delay, v.exhaust_close_delay);
  quiet_ticks_ = static_cast<std::int64_t>(std::ceil((lag + p.rest_quiet) / period - 1e-9));
  const double open = v.dead_time + std::max(v.supply_open_delay, v.exhaust_open_delay);
  event_ticks_ = static_cast<std::int64_t>(std::ceil(std::max(lag, open) / period - 1e-9));
  // The velocity fit's weights depend on dyn_half only. Cubic Savitzky-Golay fit centred h
  // samples back, orthogonal basis 1, j, j^2 - m2, j^3 - r j: x1' and x1'' without lag or jerk
  // bias.
  const int h = p.dyn_half;
  double S2 = 0.0, S4 = 0.0;
  for (int j = 1; j <= h; ++j) {
    S2 += 2.0 * j * j;
    S4 += 2.0 * double(j * j) * (j * j);
  }
  const double m2 = S2 / (2 * h + 1), r = S4 / S2;
  sg_n2_ = sg_n3_ = 0.0;
  for (int j = -h; j <= h; ++j) {
    const double jj = double(j), q = jj * jj - m2, t = jj * (jj * jj - r);
    sg_q_[j + h] = q;
    sg_t_[j + h] = t;
    sg_n2_ += q * q;
    sg_n3_ += t * t;
  }
  sg_S2_ = S2;
  sg_r_ = r;
  reset();
}

void RobustCore::reset() noexcept {
  mode_ = RobustMode::Settle;
  k_ = 0;
  cmd_ = 0;
  last_open_[0] = last_open_[1] = last_close_[0] = last_close_[1] = kNever;
  have_ref_ = false;
  ref_prev_ = 0.0;
  dir_ = 1;
  move_dir_ = pulse_dir_ = pulse_left_ = pulse_valve_ = fine_count_ = 0;
  dyn_wait_ = bias_dir_ = 0;
  path_reset();
  pair_pending_ = false;
  pulse_pred_ = 0.0;
  have_rest_ = false;
  rest_x3_ = rest_x_ = 0.0;
  sec_ = sec_x_ = 0.0;
  stuck_seen_ = sec_on_ = false;
  land_[0] = land_[1] = 0.0;
  land_dir_ = 0;
  long_move_ = false;
  nb_ = ib_ = 0;
  th_ << m_.Kl, m_.Ml, m_.Ll, 0.0;
  // Prior: a worn or replaced clutch is within a few tens of percent of the nominal one.
  const double sf = p_.friction ? p_.friction_prior : 0.0;
  P_.setZero();
  P_(0, 0) = std::pow(0.3 * m_.Kl, 2);
  P_(1, 1) = std::pow(0.5 * m_.Ml + 5000.0, 2);
  P_(2, 2) = std::pow(0.3 * m_.Ll, 2);
  P_(3, 3) = sf * sf;
  updates_ = 0;
  gain_[0] = gain_[1] = 1.0;
}

double RobustCore::fl_hat(double x1) const noexcept {
  return th_(0) * (1.0 - std::exp(-th_(2) * x1)) - th_(1) * x1;
}

void RobustCore::path_shape(double x1, double& f0, double& f1) const noexcept {
  const double e = std::exp(-th_(2) * x1);
  f0 = 1.0 - e;            // d fl / d Kl
  f1 = th_(0) * x1 * e;    // d fl / d Ll
}

void RobustCore::path_reset() noexcept {
  bk_ = bl_ = 0.0;
  pc_[0] = std::pow(0.3 * m_.Kl, 2);
  pc_[1] = 0.0;
  pc_[2] = std::pow(0.3 * m_.Ll, 2);
}

double RobustCore::x3_target(double x1, int d) const noexcept {
  double b = 0.0;
  if (d == bias_dir_) {
    double f0, f1;
    path_shape(x1, f0, f1);
    b = f0 * bk_ + f1 * bl_;
  }
  return m_.V(x1) / m_.A * (fl_hat(x1) + double(d) * th_(3) + b + m_.A * m_.P0);
}

double RobustCore::slope(double x1, int d) const noexcept {
  constexpr double h = 0.1e-3;
  const double s = (x3_target(x1 + h, d) - x3_target(x1 - h, d)) / (2.0 * h);
  // Where the load is flat the air fixes the position poorly; never plan as if it were free.
  return std::max(s, 0.3 * m_.A * m_.P0);
}

double RobustCore::rate(int i, double p) const noexcept {
  const double RT = m_.R * m_.T0;
  if (i == 0) {
    if (p >= m_.PS) return 0.0;
    return RT * umax_[0] * gain_[0] * (p_.valves.orifice ? orifice_.fraction(p / m_.PS) : 1.0);
  }
  if (p <= m_.P0) return 0.0;
  return RT * umax_[1] * gain_[1] *
         (p_.valves.orifice ? p / m_.PS * orifice_.fraction(m_.P0 / p) : 1.0);
}

double RobustCore::open_time(int i, int n) const noexcept {
  return std::max(0.0, double(n) * T_ + close_lag_[i] - open_lag_[i]);
}

double RobustCore::in_flight(int i, double p) const noexcept {
  const double now = double(k_) * T_;
  const double t_open = double(last_open_[i]) * T_ + open_lag_[i];
  double t_close;
  if (cmd_ != 0 && valve_of(cmd_) == i) {
    t_close = now + close_lag_[i];
  } else {
    if (last_close_[i] < last_open_[i] || last_open_[i] == kNever) return 0.0;
    t_close = double(last_close_[i]) * T_ + close_lag_[i];
  }
  return std::max(0.0, t_close - std::max(now, t_open)) * rate(i, p);
}

bool RobustCore::pipeline_busy() const noexcept {
  if (cmd_ != 0) return true;
  const std::int64_t last = std::max(last_close_[0], last_close_[1]);
  return k_ - last < quiet_ticks_;
}

bool RobustCore::at_rest(double& x_avg, double& p_avg) const noexcept {
  const int n = p_.rest_window;
  if (nb_ < n || pipeline_busy()) return false;
  double xmin = xb_[0], xmax = xb_[0], pmin = pb_[0], pmax = pb_[0], sx = 0.0, sp = 0.0;
  for (int j = 0; j < n; ++j) {
    const int idx = (ib_ - 1 - j + RobustParams::kMaxWindow) % RobustParams::kMaxWindow;
    const double x = xb_[idx], pp = pb_[idx];
    if (j == 0) { xmin = xmax = x; pmin = pmax = pp; }
    xmin = std::min(xmin, x); xmax = std::max(xmax, x);
    pmin = std::min(pmin, pp); pmax = std::max(pmax, pp);
    sx += x;
    sp += pp;
  }
  if (xmax - xmin >= p_.rest_band_x || pmax - pmin >= p_.rest_band_p) return false;
  const int t = n / 3;
  if (p_.rest_curve > 0.0 && t > 0) {
    // A slow swing's turning point is still for a window too: its ends lie on the same side
    // of its middle. Thirds of the window (oldest, middle, newest); the middle one centred
    // exactly (two offsets averaged where n - t is odd), so a steady drift scores zero.
    constexpr int K = RobustParams::kMaxWindow;
    const int m0 = (n - t) / 2, m1 = (n - t + 1) / 2;
    double a = 0.0, b = 0.0, c = 0.0;
    for (int j = 0; j < t; ++j) {
      c += xb_[(ib_ - 1 - j + 2 * K) % K];
      a += xb_[(ib_ - n + j + 2 * K) % K];
      b += 0.5 * (xb_[(ib_ - n + m0 + j + 2 * K) % K] + xb_[(ib_ - n + m1 + j + 2 * K) % K]);
    }
    if (std::fabs(a + c - 2.0 * b) / t >= p_.rest_curve) return false;
  }
  x_avg = sx / n;
  p_avg = sp / n;
  return true;
}

void RobustCore::rls(double x1, double p, int d, double noise) noexcept {
  const double y = m_.A * (p - m_.P0);
  const double e = std::exp(-th_(2) * x1);
  const double fc = p_.friction ? double(d) : 0.0;
  const double yhat = th_(0) * (1.0 - e) - th_(1) * x1 + fc * th_(3);
  Vec4 phi;
  phi << 1.0 - e, -x1, th_(0) * x1 * e, fc;  // d yhat / d theta (Ll enters non-linearly)
  const Vec4 Pphi = P_ * phi;
  const double lam = p_.forgetting;
  const Vec4 g = Pphi / (lam * noise * noise + phi.dot(Pphi));
  th_ += g * (y - yhat);
  P_ = (P_ - g * Pphi.transpose()) / lam;
  P_ = 0.5 * (P_ + P_.transpose());  // stays symmetric in floating point
  // Projection onto plausible clutches.
  const double v[4] = {th_(0), th_(1), th_(2), th_(3)};
  project(v);
  ++updates_;
}

void RobustCore::learn_moving() noexcept {
  const int h = p_.dyn_half, K = RobustParams::kMaxWindow, n = 2 * h + 1;
  if (nb_ < n) return;
  if (dyn_wait_ > 0) {
    --dyn_wait_;
    return;
  }
  // At rest (most ticks): the window's ends tell it without the fit.
  const int c = (ib_ - 1 - h + K) % K;
  const double span = xb_[(ib_ - 1 + K) % K] - xb_[(ib_ - n + K) % K];
  if (std::fabs(span) < p_.dyn_v_min * double(h) * T_) return;
  // A valve event inside the window bends the pressure and the acceleration: no sample.
  const std::int64_t last = std::max(std::max(last_open_[0], last_open_[1]), std::max(last_close_[0], last_close_[1]));
  if (k_ - last <= n + event_ticks_) return;
  // The Savitzky-Golay fit (weights from the constructor) centred h samples back.
  const double xc = xb_[c];
  double s1 = 0.0, s2 = 0.0, s3 = 0.0, xmin = xc, xmax = xc;
  for (int j = -h; j <= h; ++j) {
    const double x = xb_[(c + j + K) % K];
    const double u = x - xc;
    s1 += double(j) * u;
    s2 += sg_q_[j + h] * u;
    s3 += sg_t_[j + h] * u;
    xmin = std::min(xmin, x);
    xmax = std::max(xmax, x);
  }
  const double v = (s1 / sg_S2_ - sg_r_ * s3 / sg_n3_) / T_;
  // Off both stops (they carry the load) and sliding: past the Stribeck range only Fc is left.
  if (std::fabs(v) < p_.dyn_v_min || xmin <= 2.0 * near_zero_ || xmax >= m_.x1_max - 2.0 * near_zero_) return;
  const double a = 2.0 * s2 / (sg_n2_ * T_ * T_);
  const double y = m_.A * (pb_[c] - m_.P0) - m_.M * a - m_.D * v;
  // Not into the RLS: a one-way sweep cannot tell Kl, Ml, Ll and Fc apart, and the estimate
  // drifts onto its bounds. What the move needs is the estimate's error along its own path,
  // in the two shapes a wrong clutch gives it (a wrong Kl and a wrong Ll): a small RLS of
  // those, from the preset's prior again at every rest and reversal.
  const int d = v > 0.0 ? 1 : -1;
  if (d != bias_dir_) {
    bias_dir_ = d;
    path_reset();
  }
  double f0, f1;
  path_shape(xc, f0, f1);
  const double err = y - fl_hat(xc) - double(d) * th_(3) - (f0 * bk_ + f1 * bl_);
  const double q0 = pc_[0] * f0 + pc_[1] * f1, q1 = pc_[1] * f0 + pc_[2] * f1;
  const double den = p_.dyn_noise * p_.dyn_noise + f0 * q0 + f1 * q1;
  const double g0 = q0 / den, g1 = q1 / den;
  bk_ = std::clamp(bk_ + g0 * err, -0.5 * m_.Kl, 0.5 * m_.Kl);
  bl_ = std::clamp(bl_ + g1 * err, -0.5 * m_.Ll, 0.5 * m_.Ll);
  pc_[0] -= g0 * q0;
  pc_[1] -= g0 * q1;
  pc_[2] -= g1 * q1;
  dyn_wait_ = p_.dyn_every - 1;
}

bool RobustCore::land_on() const noexcept {
  return p_.friction && p_.land_rate > 0.0 && stuck_seen_;
}

double RobustCore::tol(double x1_ref) const noexcept {
  return (x1_ref >= p_.fine_min && x1_ref <= p_.fine_max) ? p_.fine_tol : p_.coarse_tol;
}

void RobustCore::plan(double xa, double pa, double e) noexcept {
  const int d = e > 0.0 ? 1 : -1;
  const int i = valve_of(d), j = 1 - i;
  double S = slope(xa, d);
  // Near the last fine pulse, its measured air per position: two rests of the same plant a
  // fraction of a millimetre apart say more about the slope there than the estimate does (its
  // error is what made the pulse miss).
  if (sec_on_ && sec_ > 0.0 && std::fabs(xa - sec_x_) < p_.sec_reach)
    S = std::clamp(sec_, 0.3 * m_.A * m_.P0, 3.0 * S);  // within 3x of the estimate's
  // Air to the target. On a reversal with friction, from the air measured at this rest to the
  // target's air approached in direction d: the piston also has to cross its stick band (2 Fc),
  // which the slope alone does not see.
  double need = S * std::fabs(e);
  // Only for a friction the estimate is sure of (above twice its own std and 20 N).
  const bool sticky = p_.friction && th_(3) > std::max(kFrictionSure, 2.0 * std::sqrt(std::max(0.0, P_(3, 3)))) &&
                      (stuck_seen_ || !p_.stick_seen);
  if (sticky && d != dir_) {
    const double across = double(d) * (x3_target(ref_prev_, d) - pa * m_.V(xa));
    if (across > 0.0) need = std::max(need, across);
  }
  const double tolJ = 0.5 * tol(ref_prev_) * S;
  const double ri = rate(i, pa), rj = rate(j, pa);
  // Best single pulse.
  int best = 0;
  double best_res = need;
  for (int n = 1; n <= p_.max_pulse; ++n) {
    const double r = std::fabs(open_time(i, n) * ri - need);
    if (r < best_res) { best_res = r; best = n; }
    if (open_time(i, n) * ri > need) break;
  }
  int first = 0;
  bool pair = false;
  if (best > 0 && best_res <= 2.0 * tolJ) {
    first = best;  // one pulse lands inside the tolerance
  } else if (!pair_pending_ && rj > 0.0 && fine_count_ < p_.max_fine_pulses &&
             std::fabs(e) > 2.0 * tol(ref_prev_)) {
    // Below the smallest pulse and well outside the tolerance: a pulse past the target and
    // one back whose net air fits, the shortest first pulse that allows it. The pulse back is
    // re-planned from the rest the first one reaches, and may not start another pair (no
    // ping-pong between two rests that each look like the first half of a pair).
    int near_n1 = 0;
    double near_r = need;
    for (int n1 = 1; n1 <= std::min(12, p_.max_pulse) && !pair; ++n1) {
      const double back = open_time(i, n1) * ri - need;
      if (back <= 0.0) continue;
      if (back > S * p_.pair_reach) break;  // no long excursion past the target
      for (int n2 = 1; n2 <= p_.max_pulse; ++n2) {
        const double r = std::fabs(open_time(j, n2) * rj - back);
        if (r <= tolJ) { first = n1; pair = true; break; }
        if (r < near_r) { near_r = r; near_n1 = n1; }
        if (open_time(j, n2) * rj > back) break;
      }
    }
    // No pair fits the tolerance where the pulses are coarse: the nearest, if it more than
    // halves the error (a single pulse could not).
    if (!pair && near_n1 > 0 && near_r < p_.pair_gain * need && near_r < best_res &&
        fine_count_ + 2 <= p_.max_fine_pulses) {
      first = near_n1;
      pair = true;
    }
  }
  if (first == 0) {
    // A single pulse must really improve on holding still: by a fifth while fine pulses are
    // left, by half once they are used up (no hunting between two rests).
    const double keep = fine_count_ < p_.max_fine_pulses ? 0.8 : 0.5;
    if (best > 0 && best_res < keep * need) first = best;
  }
  pair_pending_ = pair;
  if (first == 0) {
    mode_ = RobustMode::Hold;
    return;
  }
  pulse_valve_ = i;
  pulse_dir_ = d;
  pulse_left_ = first;
  pulse_pred_ = open_time(i, first) * ri;
  mode_ = RobustMode::Pulse;
}

void RobustCore::on_rest(double xa, double pa) noexcept {
  const double x3a = pa * m_.V(xa);
  // Since the last rest: how far the piston went (rest_x_ is the previous rest once there is one).
  const double dx = xa - rest_x_;
  const bool after_pulse = pulse_pred_ > 0.0 && have_rest_;
  const bool moved = have_rest_ && std::fabs(dx) > kMoved;
  if (after_pulse) {
    // What a fine pulse's two rests tell: the air it moved and how far.
    const double dx3 = x3a - rest_x3_;
    if (p_.adapt_valves && pulse_pred_ > 0.5) {
      const double r = std::fabs(dx3) / pulse_pred_;
      if (r > 0.5 && r < 2.0) {
        double& g = gain_[pulse_valve_];
        g = std::clamp(g * (1.0 + p_.valve_gain_rate * (r - 1.0)), p_.valve_gain_min, p_.valve_gain_max);
      }
    }
    // Its air went in but moved the piston by less than a quarter of what that air moves it on
    // the estimate's slope, off both stops: the piston sticks (for good).
    const bool off_stops = xa > 2.0 * near_zero_ && xa < m_.x1_max - 2.0 * near_zero_;
    if (off_stops && std::fabs(dx3) > 0.5 * pulse_pred_ &&
        std::fabs(dx) < 0.25 * std::fabs(dx3) / slope(xa, pulse_dir_))
      stuck_seen_ = true;
    // The measured slope only from a pulse that moved the piston clearly, with the air, on a
    // piston that does not stick: with friction the air between two rests is also the change
    // of the friction's share (a stuck pulse's air comes out in the next one).
    if (stuck_seen_ || (p_.friction && th_(3) > kFrictionSure)) {
      sec_ = 0.0;
    } else if (std::fabs(dx) > 2.0 * p_.rest_band_x && dx * dx3 > 0.0) {
      sec_ = dx3 / dx;
      sec_x_ = 0.5 * (xa + rest_x_);
      // The estimate's slope sized a pulse that made the error worse: from here on to this
      // target the measured one sizes them (else the two rests about the target alternate).
      // Not the first pulse of a pair: that one goes past the target on purpose.
      if (!pair_pending_ && std::fabs(ref_prev_ - xa) > std::fabs(ref_prev_ - rest_x_)) sec_on_ = true;
    }
  }
  if (land_dir_ != 0 && land_on()) {
    // The first rest after a move: how far past its target it froze (integral action on aim).
    double& l = land_[valve_of(land_dir_)];
    l = std::clamp(l + p_.land_rate * double(land_dir_) * (xa - ref_prev_), -p_.land_max, p_.land_max);
  }
  land_dir_ = 0;
  pulse_pred_ = 0.0;
  if (moved) dir_ = dx > 0.0 ? 1 : -1;
  // Off the rest stop only: there the stop carries the load. A rest after a pulse that did not
  // move the piston lies inside the stick band: the weaker measurement.
  const bool stuck = after_pulse && !moved;
  if (p_.adapt_load && xa > 2.0 * near_zero_) rls(xa, pa, dir_, stuck ? p_.stuck_noise : p_.force_noise);
  rest_x3_ = x3a;
  rest_x_ = xa;
  have_rest_ = true;
  // The rest corrected the estimate here; the next motion measures its own error.
  bias_dir_ = 0;
  path_reset();
}

int RobustCore::want(double x1, double p, double x1_ref) noexcept {
  xb_[ib_] = x1;
  pb_[ib_] = p;
  ib_ = (ib_ + 1) % RobustParams::kMaxWindow;
  if (nb_ < RobustParams::kMaxWindow) ++nb_;
  const double x3 = p * m_.V(x1);
  if (p_.adapt_load && p_.learn_moving) learn_moving();

  if (!have_ref_ || x1_ref != ref_prev_) {
    have_ref_ = true;
    ref_prev_ = x1_ref;
    pulse_pred_ = 0.0;  // a pulse interrupted by a new target teaches nothing
    fine_count_ = 0;
    pair_pending_ = false;
    sec_on_ = false;
    land_dir_ = 0;
    long_move_ = std::fabs(x1_ref - x1) > p_.land_min;  // counted from where the target was set
    if (x1_ref < near_zero_) {
      mode_ = RobustMode::Release;
    } else {
      const int d = x1_ref > x1 ? 1 : -1;
      const double pend = x3 + in_flight(0, p) - in_flight(1, p);
      const double need = x3_target(x1_ref, d) - pend;
      const int i = need > 0.0 ? 0 : 1;
      if (mode_ == RobustMode::Move || std::fabs(need) > 1.5 * open_time(i, 1) * rate(i, p)) {
        move_dir_ = sgn_int(need);
        mode_ = move_dir_ != 0 ? RobustMode::Move : RobustMode::Settle;
      } else if (mode_ == RobustMode::Hold) {
        mode_ = RobustMode::Settle;
      }
    }
  }

  int w = 0;
  switch (mode_) {
    case RobustMode::Release:
      // To the rest stop: exhaust until there; the stop holds it.
      if (x1 >= near_zero_) w = -1;
      else mode_ = RobustMode::Settle;
      dir_ = -1;
      break;
    case RobustMode::Move: {
      const int d = move_dir_, i = valve_of(d);
      // On a piston that sticks, aim short by the overshoot the last moves this way froze in.
      const double aim = land_on() && long_move_ ? land_[i] : 0.0;
      const double tgt = x3_target(x1_ref - double(d) * aim, x1_ref > x1 ? 1 : -1);
      const double now_c = x3 + double(d) * in_flight(i, p);  // air at rest if closed now
      if (double(d) * (x1 - x1_ref) >= 0.0) {
        // Past the target already: the load is lighter than the estimate says, and more air
        // would only carry the piston further.
        mode_ = RobustMode::Settle;
      } else if (cmd_ == d) {
        const double next_c = now_c + double(d) * rate(i, p) * T_;
        // Close now or one period later, whichever lands nearer the target's air.
        if (double(d) * (now_c - tgt) >= 0.0 || std::fabs(now_c - tgt) <= std::fabs(next_c - tgt))
          mode_ = RobustMode::Settle;
        else
          w = d;
      } else if (double(d) * (now_c - tgt) >= 0.0) {
        mode_ = RobustMode::Settle;
      } else {
        w = d;
      }
      dir_ = d;
      if (mode_ == RobustMode::Settle) land_dir_ = long_move_ ? d : 0;
      break;
    }
    case RobustMode::Pulse:
      w = pulse_dir_;
      break;
    case RobustMode::Settle:
    case RobustMode::Hold: {
      double xa = 0.0, pa = 0.0;
      if (!at_rest(xa, pa)) break;
      const bool settling = mode_ == RobustMode::Settle;
      if (settling) on_rest(xa, pa);
      const double e = x1_ref - xa;
      // Hold wakes up only at twice the tolerance: no hunting about its edge.
      const double band = (settling ? 1.0 : 2.0) * tol(x1_ref);
      mode_ = RobustMode::Hold;
      if (p_.fine && x1_ref >= near_zero_ && std::fabs(e) > band) {
        plan(xa, pa, e);  // from Hold: the same rest as before, nothing new to learn
        if (mode_ == RobustMode::Pulse) {
          ++fine_count_;
          rest_x3_ = pa * m_.V(xa);
          rest_x_ = xa;
          dir_ = pulse_dir_;
          w = pulse_dir_;
        }
      }
      break;
    }
  }
  return w;
}

void RobustCore::commit(int w) noexcept {
  if (mode_ == RobustMode::Pulse && w == pulse_dir_ && w != 0) {
    if (--pulse_left_ <= 0) mode_ = RobustMode::Settle;  // closes next period
  }
  if (w != cmd_) {
    if (cmd_ != 0) last_close_[valve_of(cmd_)] = k_;
    if (w != 0) last_open_[valve_of(w)] = k_;
    cmd_ = w;
  }
  ++k_;
}

void RobustCore::refuse() noexcept {
  if (mode_ == RobustMode::Move || mode_ == RobustMode::Pulse) mode_ = RobustMode::Settle;
  pulse_pred_ = 0.0;
  nb_ = 0;
  have_ref_ = false;  // re-plan from the next trusted sample
  commit(0);
}

LoadEstimate RobustCore::load(double x1_ref) const noexcept {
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

LoadRange load_range(const ActuatorModel& m, const RobustParams& p) noexcept {
  // The projection of rls() and set_load().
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

void RobustCore::project(const double (&v)[4]) noexcept {
  const LoadRange r = load_range(m_, p_);
  const double lo[4] = {r.lo.Kl, r.lo.Ml, r.lo.Ll, r.lo.Fc};
  const double hi[4] = {r.hi.Kl, r.hi.Ml, r.hi.Ll, r.hi.Fc};
  for (int i = 0; i < 4; ++i)
    if (std::isfinite(v[i])) th_(i) = std::clamp(v[i], lo[i], hi[i]);
}

void RobustCore::set_load(const LoadEstimate& L) noexcept {
  const double v[4] = {L.Kl, L.Ml, L.Ll, L.Fc};
  project(v);
  updates_ = std::max(0, L.updates);
}

}  // namespace clutchctl
