#include "sim/closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace clutchctl {

void RunLog::resize(std::size_t n) {
  for_each_double([n](const char*, std::vector<double>& c) { c.assign(n, 0.0); });
  for_each_int([n](const char*, std::vector<std::int8_t>& c) { c.assign(n, 0); });
}

namespace {

// Sizes the kept columns of `shape` (those of size 1) to n in L, the others stay empty.
void size_like(RunLog& L, RunLog& shape, std::size_t n) {
  L.has_ps = shape.has_ps;
  L.has_robust = shape.has_robust;
  std::vector<bool> keep;
  shape.for_each_double([&](const char*, std::vector<double>& c) { keep.push_back(!c.empty()); });
  shape.for_each_int([&](const char*, std::vector<std::int8_t>& c) { keep.push_back(!c.empty()); });
  std::size_t i = 0;
  L.for_each_double([&](const char*, std::vector<double>& c) { c.assign(keep[i++] ? n : 0, 0.0); });
  L.for_each_int([&](const char*, std::vector<std::int8_t>& c) { c.assign(keep[i++] ? n : 0, 0); });
}

// A column left out is empty; kAll: every column is kept (the default log), no test needed.
template <bool kAll, class T, class V> inline void put(std::vector<T>& c, std::size_t i, V v) noexcept {
  if (kAll || !c.empty()) c[i] = static_cast<T>(v);
}

}  // namespace

ClosedLoop::ClosedLoop(const ControllerParams& cp, const PlantParams& pp, const RunOptions& opt,
                       const LogOptions& log)
    : c_(cp), plant_(pp), opt_(opt), every_(log.every) {
  if (every_ == 0) throw std::invalid_argument("every must be at least 1");
  if (opt.changes.n > 0) plant_.set_changes(opt.changes);
  shape_.has_ps = pp.supply_tank.enabled;
  shape_.has_robust = cp.type == ControllerType::Robust;
  std::vector<std::string> names;
  shape_.for_each_double([&](const char* name, std::vector<double>&) { names.emplace_back(name); });
  shape_.for_each_int([&](const char* name, std::vector<std::int8_t>&) { names.emplace_back(name); });
  shape_names_ = names.size();
  for (const std::string& s : log.signals)
    if (std::find(names.begin(), names.end(), s) == names.end())
      throw std::invalid_argument("unknown signal '" + s + "' (this run logs: t, ref, x1, ...; ps only with the supply tank, *_hat, p_eq_std and iv_mode only with IV)");
  auto wanted = [&](const char* name) {
    return log.signals.empty() || std::find(log.signals.begin(), log.signals.end(), name) != log.signals.end();
  };
  auto mark = [&](const char* name, auto& c) {
    c.assign(wanted(name) ? 1 : 0, 0);
    if (wanted(name)) logged_.emplace_back(name);
  };
  shape_.for_each_double(mark);
  shape_.for_each_int(mark);
}

RunLog ClosedLoop::run(const double* ref, std::size_t n) {
  // Logged periods k in [ticks_, ticks_ + n) with k % every == 0.
  auto logged_before = [this](std::size_t k) { return (k + every_ - 1) / every_; };
  RunLog L;
  size_like(L, shape_, logged_before(ticks_ + n) - logged_before(ticks_));  // all allocation here
  const bool finite = every_ == 1 && logged_.size() == shape_names_ ? run_into<true>(L, ref, n)
                                                                      : run_into<false>(L, ref, n);
  if (!finite) {
    const State& x = plant_.state();
    char b[240];
    std::snprintf(b, sizeof b,
                  "the simulated state became non-finite at t = %.3f s (x1 %g m, x2 %g m/s, x3 %g J): "
                  "parameters beyond what the model can integrate",
                  plant_.time(), x(0), x(1), x(2));
    throw std::domain_error(b);
  }
  return L;
}

template <bool kAll> bool ClosedLoop::run_into(RunLog& L, const double* ref, std::size_t n) noexcept {
  std::size_t i = 0;
  for (std::size_t j = 0; j < n; ++j, ++ticks_) {
    const bool rec = kAll || ticks_ % every_ == 0;
    if (rec) {
      const State& x = plant_.state();
      put<kAll>(L.t, i, plant_.time());
      put<kAll>(L.ref, i, ref[j]);
      put<kAll>(L.x1, i, x(0));
      put<kAll>(L.x2, i, x(1));
      put<kAll>(L.x3, i, x(2));
      put<kAll>(L.p, i, plant_.pressure());
      put<kAll>(L.air_in, i, plant_.air_in());
      put<kAll>(L.air_out, i, plant_.air_out());
      if (L.has_ps) put<kAll>(L.ps, i, plant_.supply_pressure());
      put<kAll>(L.supply_open, i, plant_.supply_open());
      put<kAll>(L.exhaust_open, i, plant_.exhaust_open());
    }
    Measurement y;
    const ControllerOutput o = loop_period(c_, plant_, ref[j], opt_.full_state, y);
    if (rec) {
      put<kAll>(L.x1_meas, i, y.x1);
      put<kAll>(L.p_meas, i, y.p);
      put<kAll>(L.x2_hat, i, o.x2_hat);
      put<kAll>(L.x3_hat, i, o.x3);
      put<kAll>(L.x3_err, i, o.x3_err);
      put<kAll>(L.V1, i, o.V1);
      put<kAll>(L.V2, i, o.V2);
      put<kAll>(L.s, i, o.s);
      put<kAll>(L.z1, i, o.z1);
      put<kAll>(L.z2, i, o.z2);
      put<kAll>(L.z3, i, o.z3);
      put<kAll>(L.w, i, o.cmd.w());
      put<kAll>(L.supply_cmd, i, o.cmd.supply);
      put<kAll>(L.exhaust_cmd, i, o.cmd.exhaust);
      put<kAll>(L.law, i, static_cast<int>(o.law));
      put<kAll>(L.reason, i, static_cast<int>(o.reason));
      put<kAll>(L.timing_limited, i, o.timing_limited);
      if (L.has_robust) {
        put<kAll>(L.Kl_hat, i, o.Kl_hat);
        put<kAll>(L.Ml_hat, i, o.Ml_hat);
        put<kAll>(L.Ll_hat, i, o.Ll_hat);
        put<kAll>(L.Fc_hat, i, o.Fc_hat);
        put<kAll>(L.p_eq_std, i, o.p_eq_std);
        put<kAll>(L.iv_mode, i, static_cast<int>(o.mode));
      }
      ++i;
    }
    plant_.step(o.cmd);
    const State& x = plant_.state();
    if (!std::isfinite(x(0) + x(1) + x(2))) return ++ticks_, false;  // NaN or inf anywhere
  }
  return true;
}

RunLog run_closed_loop(const ControllerParams& cp, const PlantParams& pp, const double* ref,
                       std::size_t n, const RunOptions& opt, const LogOptions& log) {
  ClosedLoop loop(cp, pp, opt, log);
  return loop.run(ref, n);
}

}  // namespace clutchctl
