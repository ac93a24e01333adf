// The closed loop of a whole run in C++: measure -> controller tick -> plant period, every
// period, logging every signal. Python calls this once per run.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "controller/controller.hpp"
#include "plant/plant.hpp"

namespace clutchctl {

// Every logged signal, one entry per period, sampled at the start of the period (t_k), with the
// command the controller gave at t_k. Air totals are cumulative up to t_k.
struct RunLog {
  std::vector<double> t, ref, x1, x2, x3, p, x1_meas, p_meas, x2_hat, x3_hat, x3_err, V1, V2,
      s, z1, z2, z3, air_in, air_out;
  // Supply tank pressure [Pa abs]: a column only with the tank on (has_ps), so that the paper
  // and realistic logs keep exactly their columns.
  std::vector<double> ps;
  bool has_ps = false;
  // Controller IV's load estimate [N], [N/m], [1/m], [N], its confidence [Pa] and its mode:
  // columns only when the controller is IV (has_robust).
  std::vector<double> Kl_hat, Ml_hat, Ll_hat, Fc_hat, p_eq_std;
  std::vector<std::int8_t> iv_mode;
  bool has_robust = false;
  std::vector<std::int8_t> w, supply_cmd, exhaust_cmd, supply_open, exhaust_open, law, reason,
      timing_limited;

  // Calls fn(name, column) for every column; the bindings and tests iterate with it.
  template <class F> void for_each_double(F&& fn) {
    fn("t", t); fn("ref", ref); fn("x1", x1); fn("x2", x2); fn("x3", x3); fn("p", p);
    fn("x1_meas", x1_meas); fn("p_meas", p_meas); fn("x2_hat", x2_hat); fn("x3_hat", x3_hat);
    fn("x3_err", x3_err); fn("V1", V1); fn("V2", V2); fn("s", s); fn("z1", z1); fn("z2", z2);
    fn("z3", z3); fn("air_in", air_in); fn("air_out", air_out);
    if (has_ps) fn("ps", ps);
    if (has_robust) {
      fn("Kl_hat", Kl_hat); fn("Ml_hat", Ml_hat); fn("Ll_hat", Ll_hat); fn("Fc_hat", Fc_hat);
      fn("p_eq_std", p_eq_std);
    }
  }
  template <class F> void for_each_int(F&& fn) {
    fn("w", w); fn("supply_cmd", supply_cmd); fn("exhaust_cmd", exhaust_cmd);
    fn("supply_open", supply_open); fn("exhaust_open", exhaust_open); fn("law", law);
    fn("reason", reason); fn("timing_limited", timing_limited);
    if (has_robust) fn("iv_mode", iv_mode);
  }
  void resize(std::size_t n);
};

struct RunOptions {
  bool full_state = false;  // give the controller the true velocity instead of the filter's
  // A plant that changes during the run (Plant::set_changes); empty: none.
  ChangeSchedule changes;
};

// What a run logs: every `every`-th period (counted from the run's first period, so chunks
// decimate exactly as one long run does) and only the named columns (empty: all). Columns left
// out stay empty vectors in the RunLog.
struct LogOptions {
  std::size_t every = 1;
  std::vector<std::string> signals;
};

// The closed loop kept alive between calls: run(ref, n) advances n periods from where the last
// call stopped and returns their log, so a long run can be produced in chunks of bounded memory.
// Chunks of any sizes give bit-identical samples to one run_closed_loop over the whole reference.
class ClosedLoop {
 public:
  // Throws std::invalid_argument for every == 0 or an unknown signal name.
  ClosedLoop(const ControllerParams& cp, const PlantParams& pp, const RunOptions& opt = {},
             const LogOptions& log = {});
  // Throws std::domain_error (one line: the time and the state) when the plant's state becomes
  // non-finite: parameters the integration cannot hold, never a log of NaN.
  RunLog run(const double* ref, std::size_t n);
  std::size_t ticks() const { return ticks_; }  // periods run so far
  const std::vector<std::string>& logged() const { return logged_; }  // the kept columns' names

 private:
  Controller c_;
  Plant plant_;
  RunOptions opt_;
  std::size_t every_;
  RunLog shape_;  // has_ps and which columns are kept (size 1 = kept, 0 = left out)
  std::vector<std::string> logged_;
  std::size_t shape_names_ = 0;  // columns this run has (logged_ has them all: the full log)
  std::size_t ticks_ = 0;
  // The loop of run() into L, sized for it; kAll: every period and every column logged. False:
  // it stopped at a non-finite plant state.
  template <bool kAll> bool run_into(RunLog& L, const double* ref, std::size_t n) noexcept;
};

// Runs n periods from the plant's initial state with references ref[0..n) [m]. The tick and the
// plant are fresh for every call, so the same arguments give bit-identical logs.
RunLog run_closed_loop(const ControllerParams& cp, const PlantParams& pp, const double* ref,
                       std::size_t n, const RunOptions& opt = {}, const LogOptions& log = {});

// One period of the loop, shared by run_closed_loop and by anyone stepping it themselves.
// Real-time safe: no allocation.
inline ControllerOutput loop_period(Controller& c, Plant& plant, double ref, bool full_state,
                                    Measurement& y) noexcept {
  y = plant.measure();
  ControllerInput in;
  in.x1 = y.x1;
  in.p = y.p;
  in.x1_ref = ref;
  in.has_x2 = full_state;
  in.x2 = full_state ? plant.state()(1) : 0.0;
  return c.step(in);
}

}  // namespace clutchctl
