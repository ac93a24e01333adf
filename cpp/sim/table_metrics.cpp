#include "sim/table_metrics.hpp"

#include <cmath>
#include <limits>
#include <vector>

namespace clutchctl {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double pairwise(const double* a, std::size_t n) noexcept {
  if (n < 8) {
    double r = -0.0;
    for (std::size_t i = 0; i < n; ++i) r += a[i];
    return r;
  }
  if (n <= 128) {
    double r[8];
    for (int j = 0; j < 8; ++j) r[j] = a[j];
    std::size_t i = 8;
    for (; i < n - (n % 8); i += 8)
      for (int j = 0; j < 8; ++j) r[j] += a[i + j];
    double res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
    for (; i < n; ++i) res += a[i];
    return res;
  }
  std::size_t n2 = n / 2;
  n2 -= n2 % 8;
  return pairwise(a, n2) + pairwise(a + n2, n - n2);
}

double mean(const std::vector<double>& v) noexcept {
  return v.empty() ? kNaN : numpy_sum(v.data(), v.size()) / static_cast<double>(v.size());
}

// numpy's maximum: the first if it is not smaller, or nan; a reduction keeps the first nan.
double np_max(double a, double b) noexcept { return (a >= b || std::isnan(a)) ? a : b; }

// The worst of the values: nan if there is none or one is nan (never reached).
double worst(const std::vector<double>& v) noexcept {
  if (v.empty()) return kNaN;
  double m = v[0];
  for (double x : v) {
    if (std::isnan(x)) return kNaN;
    m = np_max(m, x);
  }
  return m;
}

double max_of(const std::vector<double>& v) noexcept {
  double m = v[0];
  for (double x : v) m = np_max(m, x);
  return m;
}

std::int64_t openings(const std::int8_t* c, std::size_t n) noexcept {
  std::int64_t k = c[0] == 1;
  for (std::size_t i = 1; i < n; ++i) k += c[i] == 1 && c[i - 1] == 0;
  return k;
}

// Time from sample a to the first one in [a, b) within band of target [s], nan if none.
double first_within(const double* x1, std::size_t a, std::size_t b, double target, double band,
                    double period) noexcept {
  for (std::size_t i = a; i < b; ++i)
    if (std::fabs(x1[i] - target) < band) return static_cast<double>(i - a) * period;
  return kNaN;
}

double sign(double v) noexcept { return v > 0 ? 1.0 : v < 0 ? -1.0 : v == 0 ? 0.0 : kNaN; }

}  // namespace

double numpy_sum(const double* a, std::size_t n) noexcept { return 0.0 + pairwise(a, n); }

TableMetrics table_metrics(const double* ref, const double* x1, const std::int8_t* supply_cmd,
                           const std::int8_t* exhaust_cmd, const double* air_in, const double* air_out,
                           std::size_t n, const MetricBands& bd) {
  // Steps (metrics.steps_of): a step starts where the reference begins to change after a
  // constant stretch (sample 1 counts as after one).
  std::vector<std::size_t> start{0};
  for (std::size_t k = 1; k < n; ++k)
    if (ref[k] != ref[k - 1] && (k == 1 || ref[k - 1] == ref[k - 2])) start.push_back(k);
  const std::size_t steps = start.size();
  const std::size_t n_end = static_cast<std::size_t>(std::llround(bd.end_window / bd.period));

  std::vector<double> t02(steps), t04(steps), err_mm(steps), reached, area_t02, area_err;
  std::int64_t engage_met = 0;
  double overshoot_max = 0.0;
  std::vector<double> window;
  double prev = x1[0];  // the first step starts from the initial position
  for (std::size_t s = 0; s < steps; ++s) {
    const std::size_t a = start[s], b = s + 1 < steps ? start[s + 1] : n;
    const double target = ref[b - 1];
    const double dir = sign(target - prev);
    const double first02 = first_within(x1, a, b, target, bd.fine, bd.period);
    const double first04 = first_within(x1, a, b, target, bd.coarse, bd.period);
    // The largest excursion beyond the target (numpy's maximum: nan if one is nan) and the
    // ramp, up to the last sample off the target; one branch-free pass.
    double over = dir * (x1[a] - target);
    bool nan = false;
    std::size_t const_start = a;
    for (std::size_t i = a; i < b; ++i) {
      const double v = dir * (x1[i] - target);
      nan |= std::isnan(v);
      over = over < v ? v : over;
      const_start = ref[i] != target ? i + 1 : const_start;
    }
    if (nan) over = kNaN;
    // Steady state: mean |x1 - ref| over the last n_end samples (the whole of a shorter step).
    const std::size_t w0 = b - a >= n_end ? b - n_end : a;
    window.resize(b - w0);
    for (std::size_t i = w0; i < b; ++i) window[i - w0] = std::fabs(x1[i] - ref[i]);
    const double end_err = numpy_sum(window.data(), window.size()) / static_cast<double>(window.size());
    const double ramp = static_cast<double>(const_start - a) * bd.period;
    const double overshoot = dir != 0 ? np_max(over, 0.0) : 0.0;
    overshoot_max = s == 0 ? overshoot * 1e3 : np_max(overshoot_max, overshoot * 1e3);
    t02[s] = first02;
    t04[s] = first04;
    err_mm[s] = end_err * 1e3;
    if (!std::isnan(first02)) reached.push_back(first02);
    const bool area = target >= bd.engage_lo - 1e-12 && target <= bd.engage_hi + 1e-12 && dir != 0;
    if (area) {
      area_t02.push_back(first02);
      area_err.push_back(err_mm[s]);
      engage_met += (first02 - ramp <= bd.reach_time + 1e-9) && (end_err < bd.steady_error);
    }
    prev = target;
  }
  TableMetrics m;
  m.t_02_max = worst(t02);
  m.t_04_max = worst(t04);
  m.t_02_mean = mean(reached);
  m.unsettled = static_cast<std::int64_t>(steps - reached.size());
  m.end_error_mm_max = max_of(err_mm);
  m.end_error_mm_mean = mean(err_mm);
  m.engage_steps = static_cast<std::int64_t>(area_t02.size());
  m.engage_met = engage_met;
  m.engage_t_02_max = worst(area_t02);
  m.engage_end_error_mm_max = worst(area_err);
  m.max_overshoot_mm = 0.0 > overshoot_max ? 0.0 : overshoot_max;  // Python's max(x, 0.0)
  m.openings_supply = openings(supply_cmd, n);
  m.openings_exhaust = openings(exhaust_cmd, n);
  m.air_supplied_g = air_in[n - 1] * 1e3;
  m.air_exhausted_g = air_out[n - 1] * 1e3;
  return m;
}

}  // namespace clutchctl
